"""The input gate: bad measurements are rejected, counted and replaced by the last good ones."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.params import ParameterError
from coop_control.sensors import InputGate, InputGateParams, SensorData


def _frame(t: float, force_left=(1.0, 2.0, -24.5), joints: int = 4) -> SensorData:
    return SensorData(
        t, np.zeros(joints), np.zeros(joints), np.array([0.0, 0.0, 0.7]), np.array([0.0, 0.0, 0.0, 1.0]),
        np.zeros(3), np.zeros(3),
        wrist_force_n=np.array([force_left, (0.0, 0.0, -24.5)]), wrist_torque_nm=np.zeros((2, 3)),
    )


def test_nan_wrench_is_rejected_counted_and_the_last_good_value_held():
    gate = InputGate()
    good = gate.filter(_frame(0.00))
    assert gate.rejected == 0
    out = gate.filter(_frame(0.01, force_left=(np.nan, 0.0, 0.0)))
    assert gate.rejected == 1 and gate.rejected_by_channel['wrench_left'] == 1
    np.testing.assert_array_equal(out.wrist_force_n[0], good.wrist_force_n[0])
    np.testing.assert_array_equal(out.wrist_force_n[1], [0.0, 0.0, -24.5])   # the other hand is untouched


def test_implausible_force_is_rejected():
    gate = InputGate(InputGateParams(max_wrist_force_n=300.0))
    gate.filter(_frame(0.0))
    out = gate.filter(_frame(0.01, force_left=(0.0, 0.0, 5000.0)))
    assert gate.rejected == 1
    assert out.wrist_force_n[0, 2] == pytest.approx(-24.5)


def test_bad_state_before_any_good_one_gives_nothing_and_later_holds():
    gate = InputGate()
    bad = _frame(0.0)
    bad.base_position_m = np.array([np.nan, 0.0, 0.7])
    assert gate.filter(bad) is None
    gate.filter(_frame(0.01))
    bad.t_s = 0.02
    assert not gate.state_held(0.01)
    out = gate.filter(bad)
    assert gate.rejected == 2
    np.testing.assert_array_equal(out.base_position_m, [0.0, 0.0, 0.7])
    assert gate.state_held(0.02)                     # what the agent gets is the state of 0.01 s
    assert gate.state_held(0.03) and gate.held_frame(0.03, out).t_s == 0.03
    gate.filter(_frame(0.04, force_left=(np.nan,) * 3))
    assert not gate.state_held(0.04)                 # a rejected wrench leaves the state fresh


def test_stale_after_100_ms_without_good_data_and_recovers():
    gate = InputGate()
    gate.filter(_frame(0.0))
    assert not gate.stale(0.05)
    for k in range(1, 15):     # 140 ms of NaN wrenches
        gate.filter(_frame(0.01 * k, force_left=(np.nan,) * 3))
    assert gate.stale(0.14)
    gate.filter(_frame(0.15))
    assert not gate.stale(0.15)


def test_gate_parameters_are_validated():
    with pytest.raises(ParameterError, match='stale_after_s'):
        InputGateParams.from_dict({'stale_after_s': -1.0})
