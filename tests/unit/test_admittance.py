"""Hand admittance (Sect. IV): steady state K^-1 R_F^T (f - f_bar), exact step response, stability, bound."""

import math

import numpy as np
import pytest

from coop_control.admittance import (
    FOLLOWER_ADMITTANCE,
    LEADER_ADMITTANCE,
    AdmittanceParams,
    HandAdmittance,
    nominal_vertical_force,
)
from coop_control.local_frame import LocalFrame
from coop_control.params import ParameterError

R_REF = np.array([0.25, 0.2, 0.8])


def _run(adm: HandAdmittance, force: np.ndarray, frame: LocalFrame, steps: int) -> np.ndarray:
    for _ in range(steps):
        r, _ = adm.step(force, frame)
    return r


@pytest.mark.parametrize('params', [LEADER_ADMITTANCE, FOLLOWER_ADMITTANCE])
def test_steady_state_in_rotated_frame(params):
    f_bar_z = nominal_vertical_force(10.0)          # -49.05 N on this robot, -24.5 N per hand
    adm = HandAdmittance(params, 0.01, R_REF, nominal_vertical_force_n=f_bar_z)
    frame = LocalFrame(np.array([0.4, -1.0]), 0.7)
    force = np.array([1.5, -0.8, 0.5 * f_bar_z + 2.0])
    r = _run(adm, force, frame, 6000)
    rot = frame.rotation3()
    expected = np.linalg.solve(np.diag(params.stiffness_npm), rot.T @ (force - np.array([0, 0, 0.5 * f_bar_z])))
    np.testing.assert_allclose(r - R_REF, expected, atol=1e-6)
    np.testing.assert_allclose(adm.steady_state_displacement(force, frame), expected)
    assert np.all(np.abs(expected) > 1e-3)          # the test is not trivial


def _overdamped_step(m: float, c: float, k: float, u: float, t: float) -> tuple[float, float]:
    """Analytic response of m x'' + c x' + k x = u from rest (two real poles)."""
    s1, s2 = np.roots([m, c, k])
    x = (u / k) * (1.0 + (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s1 - s2))
    xd = (u / k) * s1 * s2 * (math.exp(s1 * t) - math.exp(s2 * t)) / (s1 - s2)
    return x, xd


def test_follower_step_response_matches_mass_spring_damper():
    adm = HandAdmittance(FOLLOWER_ADMITTANCE, 0.01, R_REF)
    frame = LocalFrame(np.zeros(2), 0.0)
    force = np.array([1.0, -0.5, 4.0])
    m, c, k = FOLLOWER_ADMITTANCE.mass_kg, FOLLOWER_ADMITTANCE.damping_nspm, FOLLOWER_ADMITTANCE.stiffness_npm
    for n in range(1, 600):
        r, r_dot = adm.step(force, frame)
        for axis in range(3):
            x, xd = _overdamped_step(m[axis], c[axis], k[axis], force[axis], n * 0.01)
            assert r[axis] - R_REF[axis] == pytest.approx(x, abs=1e-10)
            assert r_dot[axis] == pytest.approx(xd, abs=1e-10)
    assert r[0] - R_REF[0] == pytest.approx(1.0 / 20.0, rel=0.1)   # approaching K^-1 f after 6 s


def test_leader_gains_stable_at_100hz():
    adm = HandAdmittance(LEADER_ADMITTANCE, 0.01, R_REF)
    for axis in range(3):
        assert np.max(np.abs(np.linalg.eigvals(adm.a_d[axis]))) < 1.0
    rng = np.random.default_rng(0)
    frame = LocalFrame(np.zeros(2), 0.3)
    peak = 0.0
    for _ in range(3000):                            # noisy bounded force: bounded, small response
        r, r_dot = adm.step(rng.normal(0.0, 20.0, 3), frame)
        peak = max(peak, float(np.max(np.abs(r - R_REF))))
    assert peak < 0.1
    assert not np.any(adm.clamped)


def test_bound_clamps_and_stops_outward_velocity():
    adm = HandAdmittance(FOLLOWER_ADMITTANCE, 0.01, R_REF)
    frame = LocalFrame(np.zeros(2), 0.0)
    for _ in range(500):
        r, r_dot = adm.step(np.array([50.0, -50.0, 0.0]), frame)
        assert np.all(np.abs(r - R_REF) <= 0.15 + 1e-12)
    assert r[0] - R_REF[0] == pytest.approx(0.15)
    assert r[1] - R_REF[1] == pytest.approx(-0.15)
    assert r_dot[0] == 0.0 and r_dot[1] == 0.0
    assert adm.clamped[0] and adm.clamped[1] and not adm.clamped[2]
    r, r_dot = adm.step(np.zeros(3), frame)          # released: comes back inside
    assert r_dot[0] < 0 and r_dot[1] > 0


def test_params_validation_names_the_key():
    assert LEADER_ADMITTANCE.stiffness_npm == (500.0, 500.0, 500.0)
    assert LEADER_ADMITTANCE.damping_nspm == (200.0, 200.0, 200.0)
    assert FOLLOWER_ADMITTANCE.stiffness_npm == (20.0, 20.0, 100.0)
    with pytest.raises(ParameterError, match='^stiffness_npm'):
        AdmittanceParams.from_dict({'stiffness_npm': [20, -1, 100]})
    with pytest.raises(ParameterError, match='^follower.stiffnes'):
        AdmittanceParams.from_dict({'stiffnes': [1, 1, 1]}, prefix='follower')
    p = AdmittanceParams.from_dict({'stiffness_npm': [20, 20, 10]})
    assert p.stiffness_npm == (20.0, 20.0, 10.0)


def test_yaml(tmp_path):
    path = tmp_path / 'a.yaml'
    path.write_text('follower:\n  stiffness_npm: [20, 20, 10]\n  damping_nspm: [50, 50, -150]\n')
    with pytest.raises(ParameterError, match='follower.damping_nspm'):
        AdmittanceParams.from_yaml(path, section='follower')
