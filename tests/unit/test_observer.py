"""Disturbance observer (Smaldone et al. 2019) on the extended LIP with a constant disturbance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.lip import ExtendedLip, pendulum_frequency
from coop_control.observer import DisturbanceObserver, ObserverParams, disturbance_offset
from coop_control.params import ParameterError

ETA = pendulum_frequency(38.0, 0.75, -49.05)
DELTA = 0.01


def _drive(observer: DisturbanceObserver, w_true: np.ndarray, ticks: int, noise_m: float = 0.0,
           seed: int = 0, sway_mps: float = 0.2, use_estimate: bool = True) -> tuple[list[np.ndarray], np.ndarray]:
    """Exact LIP with a constant disturbance in closed loop with the observer: the ZMP velocity holds the DCM
    still, ``u = k (x_u + w_hat / eta^2 - z)`` (a crude stabiliser fed the estimate, or w_hat = 0 when
    ``use_estimate`` is false), plus a bounded sway. Returns the estimates of every tick and the DCM trajectory."""
    rng = np.random.default_rng(seed)
    plant = ExtendedLip(ETA, DELTA)
    s = np.array([[0.01, -0.02], [0.05, 0.0], [0.0, 0.0]])
    history, dcm_history = [], []
    for k in range(ticks):
        com_meas = s[0] + noise_m * rng.standard_normal(2)
        w_hat = observer.update(com_meas, s[1], s[2])
        history.append(w_hat)
        dcm = s[0] + s[1] / ETA
        dcm_history.append(dcm)
        offset = disturbance_offset(w_hat if use_estimate else np.zeros(2), ETA)
        sway = sway_mps * np.array([math.cos(3 * k * DELTA), math.sin(2 * k * DELTA)])
        s = plant.step(s, 8.0 * (dcm + offset - s[2]) + sway, w_true)
    return history, np.array(dcm_history)


@pytest.mark.parametrize('use_velocity', [False, True])
def test_estimate_converges_to_constant_disturbance(use_velocity):
    w_true = np.array([0.4, -0.25])
    observer = DisturbanceObserver(ObserverParams(use_com_velocity=use_velocity), ETA, DELTA)
    history, _ = _drive(observer, w_true, 200)
    np.testing.assert_allclose(history[100], w_true, rtol=0.1)       # after 1 s
    np.testing.assert_allclose(history[-1], w_true, rtol=1e-4)
    np.testing.assert_allclose(observer.estimate, w_true, rtol=1e-4)
    assert np.all(np.isfinite(observer.state))


def test_error_dynamics_have_the_configured_eigenvalues():
    rates = (6.0, 9.0, 13.0)
    observer = DisturbanceObserver(ObserverParams(pole_rates_radps=rates), ETA, DELTA)
    f, h, gain = observer._f, observer._h, observer.gain
    eig = np.sort(np.real(np.linalg.eigvals((np.eye(3) - gain @ h) @ f)))
    np.testing.assert_allclose(eig, np.sort(np.exp(-np.array(rates) * DELTA)), atol=1e-9)
    slow = DisturbanceObserver(ObserverParams(pole_rates_radps=(1.0, 1.5, 2.0)), ETA, DELTA)
    # slower poles: still far from the true disturbance after 1 s
    history, _ = _drive(slow, np.array([0.4, -0.25]), 101)
    assert abs(history[100][0] - 0.4) > 0.04


def test_noise_is_filtered_and_reset_forgets():
    w_true = np.array([0.3, 0.1])
    observer = DisturbanceObserver(ObserverParams(), ETA, DELTA)
    history = np.array(_drive(observer, w_true, 400, noise_m=1e-4)[0])
    assert np.all(np.abs(history[200:] - w_true).max(axis=0) < 0.1)
    before = observer.estimate.copy()
    out = observer.update(np.array([np.nan, 0.0]), None, np.zeros(2))
    np.testing.assert_array_equal(out, before)                     # a NaN measurement is ignored
    np.testing.assert_array_equal(observer.estimate, before)
    observer.reset()
    np.testing.assert_array_equal(observer.estimate, np.zeros(2))
    assert observer.state is None
    # a disturbance known beforehand is the estimate until a finite measurement starts the observer
    observer.reset(np.array([0.2, -0.1]))
    observer.update(np.zeros(2), None, np.array([np.nan, np.nan]))
    assert observer.state is None
    np.testing.assert_array_equal(observer.estimate, [0.2, -0.1])


def test_closed_loop_on_the_estimate_holds_the_dcm_under_a_disturbance():
    """Fed w_hat, the stabiliser puts the ZMP at x_u + w / eta^2 and the DCM stays put once the estimate has
    converged; with w_hat dropped the same loop lags and the DCM runs away at w k / (eta (k - eta)), 0.2 m/s."""
    w_true = np.array([0.4, -0.25])
    history, dcm = _drive(DisturbanceObserver(ObserverParams(), ETA, DELTA), w_true, 300, sway_mps=0.0)
    np.testing.assert_allclose(history[-1], w_true, rtol=1e-3)
    assert np.linalg.norm(dcm[-1] - dcm[100]) < 0.005              # still after the estimate converged
    _, dcm_blind = _drive(DisturbanceObserver(ObserverParams(), ETA, DELTA), w_true, 300, sway_mps=0.0,
                          use_estimate=False)
    assert np.linalg.norm(dcm_blind[-1] - dcm_blind[100]) > 0.2


def test_disturbance_offset_is_w_over_eta_squared():
    np.testing.assert_allclose(disturbance_offset(np.array([0.3, -0.2]), ETA), np.array([0.3, -0.2]) / ETA**2)


def test_parameter_validation():
    with pytest.raises(ParameterError) as exc:
        ObserverParams.from_dict({'pole_rates_radps': [10.0, -1.0, 12.0]})
    assert exc.value.key == 'pole_rates_radps'
    with pytest.raises(ParameterError) as exc:
        ObserverParams.from_dict({'gain': 3.0})
    assert exc.value.key == 'gain'
    with pytest.raises(ParameterError) as exc:
        ObserverParams.from_dict({'pole_rates_radps': [10.0, 12.0]})
    assert exc.value.key == 'pole_rates_radps'


def test_reset_with_a_known_disturbance_starts_there_and_still_converges():
    """Reset with the nominal load's w: the first estimate is that w (not zero), and the estimate still moves to the
    true w when the known one was wrong; a plain reset starts from zero again."""
    w_known, w_true = np.array([-0.5, 0.1]), np.array([-0.3, 0.2])
    observer = DisturbanceObserver(ObserverParams(), ETA, DELTA)
    observer.reset(w_known)
    history, _ = _drive(observer, w_true, 200)
    np.testing.assert_allclose(history[0], w_known)
    np.testing.assert_allclose(history[-1], w_true, rtol=1e-3)
    observer.reset()
    np.testing.assert_allclose(observer.update(np.zeros(2), None, np.zeros(2)), np.zeros(2))


def test_a_new_eta_keeps_the_predicted_acceleration_and_estimates_against_the_new_model():
    """``set_eta`` (the load the LIP predicts with changed): the CoM acceleration of eq. (1) at the estimate is the
    same just before and after the switch, and on a plant at the new eta the estimate settles on the true w, where
    an observer kept at the old eta takes the model's error into its w_hat (it moves with the sway)."""
    eta_new = pendulum_frequency(38.0, 0.75, -19.6)         # the same robot carrying less
    w_true = np.array([0.3, -0.2])
    switched = DisturbanceObserver(ObserverParams(), ETA, DELTA)
    kept = DisturbanceObserver(ObserverParams(), ETA, DELTA)
    plant = ExtendedLip(eta_new, DELTA)
    s = np.array([[0.01, -0.02], [0.05, 0.0], [0.03, -0.04]])
    for observer in (switched, kept):
        observer.update(s[0], s[1], s[2])
    xi = switched.state
    before = ETA**2 * (xi[0] - s[2]) + xi[2]
    switched.set_eta(eta_new)
    xi = switched.state
    np.testing.assert_allclose(eta_new**2 * (xi[0] - s[2]) + xi[2], before, atol=1e-12)
    assert switched.lip.eta == eta_new
    errors = {'switched': [], 'kept': []}
    for k in range(400):
        dcm = s[0] + s[1] / eta_new
        sway = 0.2 * np.array([math.cos(3 * k * DELTA), math.sin(2 * k * DELTA)])
        s = plant.step(s, 8.0 * (dcm + w_true / eta_new**2 - s[2]) + sway, w_true)
        for name, observer in (('switched', switched), ('kept', kept)):
            errors[name].append(np.abs(observer.update(s[0], s[1], s[2]) - w_true).max())
    assert max(errors['switched'][200:]) < 1e-3
    assert max(errors['kept'][200:]) > 20 * max(errors['switched'][200:])
