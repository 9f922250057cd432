"""Swing trajectory: end points, zero end velocity/acceleration, bump height, consistent derivatives."""

import math

import numpy as np
import pytest

from coop_control.swing import swing_trajectory, swing_yaw

START = np.array([0.0, 0.1, 0.0])
END = np.array([0.3, -0.1, 0.02])


def test_end_points_and_rest():
    for phase, target in ((0.0, START), (1.0, END)):
        pos, vel, acc = swing_trajectory(START, END, phase, 0.4, 0.05)
        np.testing.assert_allclose(pos, target, atol=1e-12)
        np.testing.assert_allclose(vel, 0.0, atol=1e-12)
        np.testing.assert_allclose(acc, 0.0, atol=1e-12)


def test_mid_swing_height():
    pos, _, _ = swing_trajectory(START, END, 0.5, 0.4, 0.05)
    assert pos[2] == pytest.approx(0.01 + 0.05)
    np.testing.assert_allclose(pos[:2], 0.5 * (START + END)[:2])


def test_derivatives_match_finite_differences():
    duration, h = 0.4, 1e-6
    for phase in (0.1, 0.37, 0.8):
        p_plus, v_plus, _ = swing_trajectory(START, END, phase + h / duration, duration, 0.05)
        p_minus, v_minus, _ = swing_trajectory(START, END, phase - h / duration, duration, 0.05)
        _, vel, acc = swing_trajectory(START, END, phase, duration, 0.05)
        np.testing.assert_allclose(vel, (p_plus - p_minus) / (2 * h), atol=1e-5)
        np.testing.assert_allclose(acc, (v_plus - v_minus) / (2 * h), atol=1e-3)


def test_yaw_takes_the_short_way():
    yaw, rate, acc = swing_yaw(3.0, -3.0, 0.5, 0.4)          # across +-pi: 0.283 rad the short way
    assert abs(abs(yaw) - math.pi) < 0.2
    assert rate > 0
    assert swing_yaw(0.2, 0.5, 1.0, 0.4)[0] == pytest.approx(0.5)
    assert swing_yaw(0.2, 0.5, 1.0, 0.4)[1] == pytest.approx(0.0)
