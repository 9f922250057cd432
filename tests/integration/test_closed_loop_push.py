"""The robust IS-MPC closed on the observer (AgentParams.mpc_state = 'observer') catches a lateral push on one G1
walking alone: where the measured state leaves the IS-MPC's feasible set, it starts from the reference state moved
part of the way (AgentParams.feasibility_blend) and the WBC's CoM feedback does the rest; without that the QP is
infeasible tick after tick and the robot falls."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from coop_control.agent import Agent, AgentParams
from coop_control.footstep import GaitParams
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
from coop_control.robot_model import load_robot
from coop_sim.world import RobotPlacement, World

PUSH_T_S, PUSH_DURATION_S, END_S = 4.0, 0.2, 6.5


def _pushed_walk(params: AgentParams, force_y_n: float) -> tuple[bool, list[float], int]:
    """(fell, the feasibility fraction of every walking tick, MPC failures) for a forward walk at 0.1 m/s pushed
    sideways at the torso."""
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    agent = Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait), params)
    torso = mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_BODY, f'r0/{robot.torso_frame}')
    z0 = float(robot.q_standing[2])
    feasibility, failures = [], 0
    for _ in range(int(round(END_S / world.control_period_s))):
        s = world.state('r0')
        if agent.plan is None and s.t_s >= 0.5 - 1e-9:
            agent.start_walking(s.t_s)
        on = PUSH_T_S <= s.t_s + 1e-9 < PUSH_T_S + PUSH_DURATION_S
        world.data.xfrc_applied[torso, :3] = (0.0, force_y_n, 0.0) if on else 0.0
        out = agent.tick(s, planner_args=(np.array([0.1, 0.0, 0.0]),))
        world.apply_command('r0', out.command)
        world.step()
        if agent.plan is not None:
            feasibility.append(out.mpc_feasibility)
            failures += not out.mpc_ok
        if s.base_position_m[2] / z0 < 0.7:
            return True, feasibility, failures
    return False, feasibility, failures


@pytest.mark.parametrize('force_y_n', [40.0, -40.0])
def test_the_closed_loop_catches_a_40_n_push_walking(force_y_n):
    fell, feasibility, failures = _pushed_walk(AgentParams(mpc_state='observer'), force_y_n)
    assert not fell
    assert failures == 0
    assert min(feasibility) < 1.0           # the measured state did leave the feasible set
    assert feasibility[-1] == 1.0           # ... and the MPC starts from it again once recovered


def test_without_the_feasibility_blend_the_same_push_fells_it():
    params = AgentParams(mpc_state='observer', feasibility_blend=(), relaxed_stability_weight=0.0)
    fell, _, failures = _pushed_walk(params, 40.0)
    assert fell
    assert failures > 10
