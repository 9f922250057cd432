"""Perturbed LIP (paper eq. 2): eta and the exact discretisation of the extended model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.lip import ExtendedLip, LipParams, pendulum_frequency
from coop_control.params import ParameterError


def _rk4(a_c: np.ndarray, b_c: np.ndarray, e_c: np.ndarray, x: np.ndarray, u: float, w: float, t_s: float,
         substeps: int = 2000) -> np.ndarray:
    h = t_s / substeps

    def f(s: np.ndarray) -> np.ndarray:
        return a_c @ s + b_c * u + e_c * w

    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_pendulum_frequency_rises_when_carrying():
    free = pendulum_frequency(38.0, 0.75, 0.0)
    assert free == pytest.approx(math.sqrt(9.81 / 0.75))
    carrying = pendulum_frequency(38.0, 0.75, -49.05)       # half of a 10 kg object hangs on the hands
    assert carrying > free
    assert carrying == pytest.approx(math.sqrt((38.0 * 9.81 + 49.05) / (38.0 * 0.75)))
    assert pendulum_frequency(38.0, 0.75, 20.0) < free     # pushed up: lighter


def test_pendulum_frequency_rejects_bad_values():
    with pytest.raises(ParameterError, match='vertical_hand_force_n'):
        pendulum_frequency(38.0, 0.75, 38.0 * 9.81 + 1.0)
    with pytest.raises(ParameterError, match='com_height_m'):
        pendulum_frequency(38.0, -0.75, 0.0)


@pytest.mark.parametrize('timestep_s', [0.01, 0.1])
def test_exact_discretisation_matches_fine_integration(timestep_s):
    eta = pendulum_frequency(38.0, 0.75, -49.05)
    lip = ExtendedLip(eta, timestep_s)
    a_c, b_c, e_c = lip.continuous()
    x0 = np.array([0.02, -0.1, 0.05])
    u, w = 0.3, -0.4
    expected = _rk4(a_c, b_c, e_c, x0, u, w, timestep_s)
    np.testing.assert_allclose(lip.step(x0, u, w), expected, rtol=0, atol=1e-12)
    # each matrix on its own (unit state, input, disturbance)
    for i in range(3):
        np.testing.assert_allclose(lip.A[:, i], _rk4(a_c, b_c, e_c, np.eye(3)[i], 0.0, 0.0, timestep_s), atol=1e-11)
    np.testing.assert_allclose(lip.B, _rk4(a_c, b_c, e_c, np.zeros(3), 1.0, 0.0, timestep_s), atol=1e-12)
    np.testing.assert_allclose(lip.E, _rk4(a_c, b_c, e_c, np.zeros(3), 0.0, 1.0, timestep_s), atol=1e-12)


def test_step_vectorised_over_axes():
    lip = ExtendedLip(3.6, 0.01)
    s = np.array([[0.0, 0.1], [0.2, -0.1], [0.01, 0.05]])
    out = lip.step(s, np.array([0.1, -0.2]), np.array([0.5, 0.0]))
    for a, (u, w) in enumerate([(0.1, 0.5), (-0.2, 0.0)]):
        np.testing.assert_allclose(out[:, a], lip.step(s[:, a], u, w))


def test_lip_params_validation():
    with pytest.raises(ParameterError, match='mass_kg'):
        LipParams.from_dict({'mass_kg': -1.0})
    with pytest.raises(ParameterError, match='com_heigth_m'):
        LipParams.from_dict({'com_heigth_m': 0.7})
    with pytest.raises(ParameterError, match='eta'):
        ExtendedLip(-1.0, 0.01)
