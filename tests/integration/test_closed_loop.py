"""Closed-loop IS-MPC modes of the agent (AgentParams.mpc_state): parameters, WBC targets, a short walk."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from coop_control.agent import MPC_STATES, Agent, AgentParams
from coop_control.params import ParameterError
from coop_sim import walk_bench as walk


def test_modes_validate():
    for mode in MPC_STATES:
        AgentParams(mpc_state=mode).validate()
    with pytest.raises(ParameterError):
        AgentParams(mpc_state='bogus').validate()
    with pytest.raises(ParameterError):
        AgentParams(mpc_state='blend', mpc_feedback_gain=0.0).validate()
    with pytest.raises(ParameterError):
        AgentParams(closed_loop_com_weight=-1.0).validate()


@pytest.mark.parametrize('mode', ['measured', 'observer'])
def test_closed_loop_walk_short(monkeypatch, mode):
    """About 4 steps forward with the MPC started from the measured state (falls within 3 s before the fix)."""
    seen = {}
    orig_init, orig_tick = Agent.__init__, Agent.tick

    def init(self, *a, **k):
        orig_init(self, *a, **k)
        self.p = dataclasses.replace(self.p, mpc_state=mode)

    def tick(self, sensors, *a, **k):
        out = orig_tick(self, sensors, *a, **k)
        if self.plan is not None:
            # the WBC is asked to track the state the MPC started from (t_k), not the prediction at t_k + delta
            seen.setdefault('ref_err', []).append(float(np.linalg.norm(out.com_ref_m[:2] - self._mpc_state[0])))
            seen['w_com'] = self.wbc.p.w_com
            if mode == 'measured':
                seen.setdefault('meas_err', []).append(float(np.linalg.norm(out.com_ref_m[:2] - out.com_m[:2])))
        return out

    monkeypatch.setattr(Agent, '__init__', init)
    monkeypatch.setattr(Agent, 'tick', tick)
    m = walk.run('forward', duration_scale=0.3, progress=False)
    assert not m['fallen'], (m['sim_time_s'], m['com_tracking_rmse_m'])
    assert m['footsteps_landed'] >= 4
    assert m['footstep_error_max_m'] < 0.02
    assert m['final_base_xy_yaw'][0] > 0.15
    assert seen['w_com'] == AgentParams().closed_loop_com_weight
    assert max(seen['ref_err']) > 1e-4       # the prediction at t_k + delta is not what the WBC tracks
    if mode == 'measured':
        assert max(seen['meas_err']) < 1e-9
    assert math.isfinite(m['com_tracking_rmse_m'])


def test_skipped_ticks_restart_the_mpc_from_the_measured_com():
    """Real-time mode on a slow host: a tick that comes a period late must not run the reference on its old
    timeline; the MPC restarts from the measured CoM, and the robot keeps walking."""
    import numpy as np

    from coop_control.agent import Agent, AgentParams
    from coop_control.footstep import GaitParams
    from coop_control.leader_planner import LeaderFootstepPlanner, LeaderPlannerParams
    from coop_control.robot_model import load_robot
    from coop_sim.world import RobotPlacement, World

    robot = load_robot('g1')
    world = World([RobotPlacement('r0', robot)])
    gait = GaitParams(step_width_m=robot.foot_separation_m)
    agent = Agent(robot, gait, LeaderFootstepPlanner(LeaderPlannerParams(), gait), AgentParams())
    z0 = robot.q_standing[2]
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
