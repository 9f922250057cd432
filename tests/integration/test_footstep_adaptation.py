"""IS-MPC with footstep adaptation (MpcParams.footstep_adaptation_m) on one G1 in MuJoCo, closed on the observer:
a lateral push that the fixed footsteps cannot recover from is caught by moving the next footsteps (the closed
loop's other recovery, AgentParams.feasibility_blend and the relaxed QP, off: it alone catches this push,
tests/integration/test_closed_loop_push.py)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from coop_control.agent import Agent, AgentParams
from coop_control.footstep import GaitParams
from coop_control.ismpc import MpcParams
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
from coop_control.robot_model import load_robot
from coop_sim.world import RobotPlacement, World

PUSH_T_S, PUSH_S, PUSH_N = 4.0, 0.2, -10.0      # towards -y, on the torso
END_S = 6.5


def _pushed_walk(adaptation_m: tuple[float, float]) -> tuple[bool, float]:
    """(fallen, largest footstep shift the MPC made, m)."""
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    params = AgentParams(mpc_state='observer', feasibility_blend=(), relaxed_stability_weight=0.0)
    agent = Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait), params,
                  mpc_params=MpcParams(footstep_adaptation_m=adaptation_m))
    torso = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, f'r0/{robot.torso_frame}')
    largest = 0.0
    for _ in range(int(round(END_S / world.control_period_s))):
        s = world.state('r0')
        if agent.plan is None and s.t_s >= 0.5 - 1e-9:
            agent.start_walking(s.t_s)
        on = PUSH_T_S <= s.t_s + 1e-9 < PUSH_T_S + PUSH_S
        world.data.xfrc_applied[torso, :3] = (0.0, PUSH_N, 0.0) if on else 0.0
        out = agent.tick(s, planner_args=(np.array([0.1, 0.0, 0.0]),))
        largest = max(largest, float(np.linalg.norm(out.footstep_shift_xy)))
        world.apply_command('r0', out.command)
        world.step()
        if s.base_position_m[2] < 0.7 * robot.q_standing[2]:
            return True, largest
    return False, largest


@pytest.mark.parametrize('adaptation_m, survives', [((0.0, 0.0), False), ((0.1, 0.1), True)])
def test_a_push_the_fixed_footsteps_cannot_take_is_caught_by_moving_them(adaptation_m, survives):
    fallen, largest = _pushed_walk(adaptation_m)
    assert fallen != survives
    if survives:
        assert largest > 0.01       # it was the footsteps that moved
