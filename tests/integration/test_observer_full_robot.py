"""The disturbance observer on the full robot in MuJoCo (not only on the LIP): one G1 stepping in place with a
constant horizontal push on both hands that its gait generator is not told of (no load feed-forward; the
whole-body QP's dynamics have it from the wrist sensors), under the WBC weights that realise the plan
(:meth:`WbcParams.lip_tracking`). Driven by the ZMP of its sole force/torque
sensors, w_hat converges to the push's disturbance of eq. (1); driven by the planned ZMP it does not (the WBC
realises c'' = eta^2 (c - z_planned) + w_hat for any w_hat)."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.agent import Agent, AgentParams
from coop_control.footstep import GaitParams
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
from coop_control.robot_model import load_robot
from coop_control.wbc import WbcParams
from coop_sim.world import RobotPlacement, World

HAND_FORCE_N = np.array([8.0, 0.0, 0.0])     # on each hand, world frame, forward
WALK_S = 6.0


def _w_hat_after_walk(observer_zmp: str) -> tuple[np.ndarray, np.ndarray, bool]:
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    agent = Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait),
                  AgentParams(mpc_state='observer', observer_zmp=observer_zmp, load_feedforward=False),
                  wbc_params=WbcParams.lip_tracking())
    for side in (0, 1):
        world.set_wrist_wrench('r0', side, HAND_FORCE_N)
    hand_forces = np.tile(HAND_FORCE_N, (2, 1))     # the WBC's dynamics know it (wrist sensors); the MPC does not
    w_hats, fallen = [], False
    for _ in range(int(round((0.5 + WALK_S) / world.control_period_s))):
        s = world.state('r0')
        if agent.plan is None and s.t_s >= 0.5 - 1e-9:
            agent.start_walking(s.t_s)
        out = agent.tick(s, planner_args=(np.zeros(3),), hand_forces_world=hand_forces)
        world.apply_command('r0', out.command)
        world.step()
        if s.t_s > WALK_S - 1.5:
            w_hats.append(out.w_hat_xy)
        if s.base_position_m[2] < 0.7 * robot.q_standing[2]:
            fallen = True
            break
    expected = agent.load_disturbance(np.tile(HAND_FORCE_N, (2, 1)), 0.0)
    return np.mean(w_hats, axis=0) if w_hats else np.full(2, np.nan), expected, fallen


@pytest.fixture(scope='module')
def measured():
    return _w_hat_after_walk('measured')


def test_observer_finds_an_unannounced_hand_push(measured):
    w_hat, expected, fallen = measured
    assert not fallen
    assert expected[0] > 0.5                  # the push is a disturbance worth finding (m/s^2)
    assert abs(w_hat[0] - expected[0]) < 0.2 * abs(expected[0]), (w_hat, expected)
    assert abs(w_hat[1]) < 0.2 * abs(expected[0]), (w_hat, expected)


def test_planned_zmp_leaves_it_unobservable(measured):
    w_hat_planned, expected, _ = _w_hat_after_walk('planned')
    assert abs(w_hat_planned[0] - expected[0]) > 2.0 * abs(measured[0][0] - expected[0]), (w_hat_planned, expected)
