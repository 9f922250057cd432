"""Closed-loop IS-MPC modes of the agent (AgentParams.mpc_state): parameters, WBC targets, a short walk."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import pathlib

import numpy as np
import pytest

from coop_control.agent import MPC_STATES, Agent, AgentParams
from coop_control.params import ParameterError

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _walk_module():
    spec = importlib.util.spec_from_file_location('walk_script_cl', ROOT / 'scripts' / 'walk.py')
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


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
    walk = _walk_module()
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
