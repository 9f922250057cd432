"""Closed-loop IS-MPC modes of the agent (AgentParams.mpc_state): parameters (walks: test_closed_loop_walk)."""

from __future__ import annotations

import pytest

from coop_control.agent import MPC_STATES, AgentParams, wbc_params_for
from coop_control.params import ParameterError
from coop_control.wbc import WbcParams


def test_modes_validate():
    for mode in MPC_STATES:
        AgentParams(mpc_state=mode)
    with pytest.raises(ParameterError):
        AgentParams(mpc_state='bogus')
    with pytest.raises(ParameterError):
        AgentParams(mpc_state='blend', mpc_feedback_gain=0.0)
    with pytest.raises(ParameterError, match='observer_zmp'):
        AgentParams(observer_zmp='contact')
    with pytest.raises(ParameterError, match='feasibility_blend'):
        AgentParams(feasibility_blend=(0.5, 1.0))
    with pytest.raises(ParameterError, match='relaxed_stability_weight'):
        AgentParams(relaxed_stability_weight=-1.0)


def test_the_observer_reads_the_measured_zmp_by_default():
    assert AgentParams().observer_zmp == 'measured'


def test_closed_loops_get_the_weights_that_realise_the_plan():
    assert wbc_params_for('reference') == WbcParams()
    for mode in ('observer', 'measured', 'blend'):
        assert wbc_params_for(mode) == WbcParams.lip_tracking()
