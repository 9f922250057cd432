"""Perturbed LIP (paper eq. 2): eta and the exact discretisation of the extended model, constant and time-varying."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.ismpc import _stability_weights
from coop_control.lip import (
    ExtendedLip,
    LipParams,
    pendulum_frequency,
    time_varying_lip,
    time_varying_stability,
)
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


def _fz_profile_n(t_s: np.ndarray) -> np.ndarray:
    """A vertical hand force that changes during the carry: 24.5 N more hanging from 0.5 s on, over 0.3 s."""
    ramp = np.clip((np.asarray(t_s) - 0.5) / 0.3, 0.0, 1.0)
    return -49.05 - 24.5 * (3 * ramp**2 - 2 * ramp**3)


def _eta_of(t_s):
    return np.sqrt((38.0 * 9.81 - _fz_profile_n(t_s)) / (38.0 * 0.75))


def _rk4_varying(x: np.ndarray, u_samples: np.ndarray, w: float, delta: float, eta_in_sample, substeps: int = 100):
    """Eq. (1) at constant height, x_c'' = eta(t)^2 (x_c - x_z) + w, x_z' = u, by fine RK4 steps; ``u`` held over
    each sample of ``delta``, ``eta_in_sample(i, t)`` the eta at time t within sample i."""
    h = delta / substeps
    for i, u in enumerate(u_samples):
        def f(t, s, i=i, u=u):
            return np.array([s[1], eta_in_sample(i, t)**2 * (s[0] - s[2]) + w, u])

        t = i * delta
        for _ in range(substeps):
            k1 = f(t, x)
            k2 = f(t + h / 2, x + h / 2 * k1)
            k3 = f(t + h / 2, x + h / 2 * k2)
            k4 = f(t + h, x + h * k3)
            x, t = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h
    return x


def _discrete_run(x: np.ndarray, u_samples: np.ndarray, w: float, delta: float) -> np.ndarray:
    n = len(u_samples)
    a, b, e = time_varying_lip(_eta_of(delta * (np.arange(n) + 0.5)), delta)   # eta of each sample at its midpoint
    for i in range(n):
        x = a[i] @ x + b[i] * u_samples[i] + e[i] * w
    return x


def _u_samples(delta: float, t_end_s: float) -> np.ndarray:
    """A ZMP velocity piecewise constant on the samples (what the MPC commands)."""
    return 0.2 * np.sin(2.0 * delta * np.arange(int(round(t_end_s / delta))))


def test_time_varying_discretisation_matches_a_fine_integration_with_varying_eta():
    x0 = np.array([0.02, -0.1, 0.05])
    w, t_end = -0.3, 1.2
    # eta held on each sample (the model's assumption): the discretisation is exact
    delta = 0.01
    u = _u_samples(delta, t_end)
    exact = _rk4_varying(x0, u, w, delta, lambda i, t: _eta_of((i + 0.5) * delta), 40)
    np.testing.assert_allclose(_discrete_run(x0, u, w, delta), exact, rtol=1e-10, atol=1e-12)
    # eta varying continuously (eq. 1 with the force profile): the sampled model converges at second order
    errors = []
    for delta in (0.02, 0.01):
        u = _u_samples(delta, t_end)
        truth = _rk4_varying(x0, u, w, delta, lambda i, t: _eta_of(t), int(round(0.5 / delta)))
        errors.append(float(np.max(np.abs(_discrete_run(x0, u, w, delta) - truth) / np.abs(truth))))
    assert errors[1] < 1e-6 and errors[1] < errors[0] / 3.0, errors
    # and a constant eta gives ExtendedLip's matrices
    a, b, e = time_varying_lip(np.full(3, 3.7), 0.01)
    lip = ExtendedLip(3.7, 0.01)
    np.testing.assert_array_equal(a[1], lip.A)
    np.testing.assert_array_equal(b[2], lip.B)
    np.testing.assert_array_equal(e[0], lip.E)


def test_time_varying_stability_condition_keeps_the_pendulum_bounded():
    delta, n = 0.01, 400
    t = delta * np.arange(n + 1)
    etas = _eta_of(delta * (np.arange(n) + 0.5))
    z = 0.05 * np.sin(3.0 * t) + 0.02 * t
    w, v0 = 0.15, 0.08
    st = time_varying_stability(etas, delta)
    rhs = float(st.left @ z[:-1] + st.right @ z[1:] + st.held * z[-1])
    x0 = rhs - st.dcm_velocity_gain * v0 - st.disturbance_gain * w      # on the stable manifold
    a, b, _e = time_varying_lip(etas, delta)
    for x_start, bounded in ((x0, True), (x0 + 1e-3, False)):
        x = np.array([x_start, v0, z[0]])
        for i in range(n):
            x = a[i] @ x + b[i] * (z[i + 1] - z[i]) / delta + _e[i] * w
        # at the end: on the stable manifold of the constant-eta LIP that follows (x_u = z_N - w / eta^2)
        miss = x[0] + x[1] / etas[-1] - (z[-1] - w / etas[-1]**2)
        if bounded:
            assert abs(miss) < 1e-9
        else:
            assert abs(miss) > 1.0      # 1 mm off at the start: e^(eta T) times that at the end
    # a constant eta: the closed form of the IS-MPC's stability row and tail
    const = time_varying_stability(np.full(n, 3.7), delta)
    q = _stability_weights(3.7, delta, n)
    np.testing.assert_allclose(np.concatenate([const.left, [0.0]]) + np.concatenate([[0.0], const.right]), q,
                               rtol=0, atol=1e-14)
    assert const.held == pytest.approx(math.exp(-3.7 * delta * n), rel=1e-12)
    assert const.dcm_velocity_gain == pytest.approx(1 / 3.7, rel=1e-14)
    assert const.disturbance_gain == pytest.approx(1 / 3.7**2, rel=1e-12)
    with pytest.raises(ParameterError, match='eta'):
        time_varying_stability(np.array([3.7, -1.0]), delta)
