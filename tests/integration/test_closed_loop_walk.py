"""Closed-loop IS-MPC modes of the agent (AgentParams.mpc_state) on one G1 in MuJoCo: a short walk, skipped ticks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.agent import Agent, AgentParams
from coop_control.footstep import GaitParams
from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
from coop_control.robot_model import load_robot
from coop_control.wbc import WbcParams
from coop_sim.world import RobotPlacement, World


def _walker(params: AgentParams) -> tuple[World, Agent]:
    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    return world, Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait), params)


@pytest.mark.parametrize('mode', ['measured', 'observer'])
def test_closed_loop_walk_short(mode):
    """About 4 steps forward with the MPC started from the measured state: stand 0.5 s, 3 s at 0.1 m/s, stop."""
    world, agent = _walker(AgentParams(mpc_state=mode))
    assert agent.wbc.p == WbcParams.lip_tracking()      # the closed loops need the QP to realise the plan
    z0 = float(agent.robot.q_standing[2])
    ref_err, meas_err, com, com_ref = [], [], [], []
    fallen = False
    for _ in range(395):
        s = world.state('r0')
        if agent.plan is None and s.t_s >= 0.5 - 1e-9:
            agent.start_walking(s.t_s)
        speed = 0.1 if s.t_s < 3.5 else 0.0
        out = agent.tick(s, planner_args=(np.array([speed, 0.0, 0.0]),))
        world.apply_command('r0', out.command)
        world.step()
        com.append(out.com_m)
        com_ref.append(out.com_ref_m)
        if agent.plan is not None:
            # the WBC is asked to track the state the MPC started from (t_k), not the prediction at t_k + delta
            ref_err.append(float(np.linalg.norm(out.com_ref_m[:2] - agent._mpc_state[0])))
            meas_err.append(float(np.linalg.norm(out.com_ref_m[:2] - out.com_m[:2])))
        if s.base_position_m[2] / z0 < 0.7:
            fallen = True
            break
    errs = [float(np.linalg.norm(L.planned.position - L.measured_xy)) for L in agent.landings]
    com, com_ref = np.array(com), np.array(com_ref)
    tracking_rmse = float(np.sqrt(np.mean(np.sum((com - com_ref)[:, :2] ** 2, axis=1))))
    assert not fallen, (world.time_s, tracking_rmse)
    assert len(errs) >= 4
    assert max(errs) < 0.02
    assert com[-1, 0] > 0.15
    assert max(ref_err) > 1e-4       # the prediction at t_k + delta is not what the WBC tracks
    if mode == 'measured':
        assert max(meas_err) < 1e-9
    assert math.isfinite(tracking_rmse)


def test_skipped_ticks_restart_the_mpc_from_the_measured_com():
    """Real-time mode on a slow host: a tick that comes a period late must not run the reference on its old
    timeline; the MPC restarts from the measured CoM, and the robot keeps walking."""
    world, agent = _walker(AgentParams())
    z0 = agent.robot.q_standing[2]
    lowest = 1.0
    for k in range(600):
        s = world.state('r0')
        if k == 50:
            agent.start_walking(s.t_s)
        if k % 100 != 99:          # every 100th period the controller misses its tick (the servos hold)
            out = agent.tick(s, planner_args=(np.array([0.1, 0.0, 0.0]),))
            world.apply_command('r0', out.command)
        world.step()
        lowest = min(lowest, s.base_position_m[2] / z0)
    assert agent.skipped_tick_resets == 5          # ticks 99, 199, .., 499 missed while walking (599 is last)
    assert lowest > 0.9
