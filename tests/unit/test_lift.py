"""The leader's lift controller: its hand-height PI and the bounds on the load it adds."""

from __future__ import annotations

import numpy as np
import pytest

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.lift import LiftController, LiftParams
from coop_control.params import ParameterError


def test_the_offset_follows_the_profile():
    lift = LiftController(lambda t_s: 0.1 * t_s)
    assert lift.offset_m == 0.0
    assert lift.offset_at(0.5) == pytest.approx(0.05) and lift.offset_m == pytest.approx(0.05)


def test_a_hand_below_its_target_gets_a_proportional_and_integral_push():
    p = LiftParams()
    lift = LiftController(lambda t_s: 0.0, p)
    error = np.array([0.01, -0.02])                               # left 1 cm low, right 2 cm high
    first = lift.extra_load_n(error, np.zeros(2))
    np.testing.assert_allclose(first, (p.kp_n_per_m + p.ki_n_per_m_s * CONTROL_PERIOD_S) * error)
    second = lift.extra_load_n(error, np.zeros(2))
    np.testing.assert_allclose(second - first, p.ki_n_per_m_s * CONTROL_PERIOD_S * error)


def test_the_extra_load_and_the_integral_are_bounded():
    p = LiftParams(max_force_n=20.0)
    lift = LiftController(lambda t_s: 0.0, p)
    for _ in range(1000):                                         # 5 cm low for 10 s: the integral saturates
        out = lift.extra_load_n(np.array([0.05, 0.05]), np.zeros(2))
    np.testing.assert_allclose(out, 20.0)
    back = lift.extra_load_n(np.zeros(2), np.zeros(2))            # on target again: the integral alone, bounded
    np.testing.assert_allclose(back, 20.0)
    assert np.all(lift.extra_load_n(np.full(2, -1.0), np.zeros(2)) == -20.0)
    with pytest.raises(ParameterError, match='ki_n_per_m_s'):
        LiftParams(ki_n_per_m_s=0.0)


def test_the_lift_predicts_the_inertial_change_of_the_load_at_its_corners():
    # 0 -> 0.1 m over 2-4 s: the profile's velocity steps by 0.05 m/s at 2 s and back at 4 s
    lift = LiftController(lambda t: float(np.interp(t, [0.0, 2.0, 4.0], [0.0, 0.0, 0.1])))
    h = lift.params.acceleration_window_s
    times = np.arange(0.0, 5.0, 0.01)
    change = lift.inertial_force_change_n(1.0, times, carried_mass_kg=5.0)
    assert np.all(change[times < 2.0 - h - 1e-9] == pytest.approx(0.0, abs=1e-9))    # linear: no change
    assert np.all(change[(times > 2.0 + h) & (times < 4.0 - h)] == pytest.approx(0.0, abs=1e-9))
    # the corner at 2 s: accelerating up pulls down (more hanging), over the window, with impulse -m dv
    around = (times > 2.0 - h) & (times < 2.0 + h)
    assert change[around].min() < 0.0 and change[around].max() <= 1e-9
    assert np.sum(change[around]) * 0.01 == pytest.approx(-5.0 * 0.05, rel=0.05)
    assert np.sum(change[(times > 4.0 - h) & (times < 4.0 + h)]) * 0.01 == pytest.approx(5.0 * 0.05, rel=0.05)
    assert not np.any(LiftController(None).inertial_force_change_n(1.0, times, 5.0))
