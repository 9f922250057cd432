"""The IS-MPC's QP in closed form and on its active set (coop_control.zmp_qp) against ProxSuite and the KKT
conditions: box bounds on the variables (the split QP) and rotated two-entry rows (the coupled QP)."""

from __future__ import annotations

import numpy as np
import proxsuite
import pytest
import scipy.sparse as sp

from coop_control.zmp_qp import BoxRows, EqualityOptimum, active_set_solve, within


def _tridiagonal_hessian(n: int, weight: float = 0.1) -> np.ndarray:
    """The IS-MPC's per-axis Hessian shape: 2 (D^T D + w I), D the first differences from a given z_0."""
    main = np.full(n, 2.0)
    main[-1] = 1.0
    return np.diag(2.0 * (main + weight)) - 2.0 * np.eye(n, k=1) - 2.0 * np.eye(n, k=-1)


def _proxsuite(h, g, a, b, c, lo, hi) -> np.ndarray:
    qp = proxsuite.proxqp.dense.QP(h.shape[0], a.shape[0], c.shape[0])
    qp.settings.eps_abs, qp.settings.eps_rel, qp.settings.max_iter = 1e-12, 0.0, 10_000
    qp.settings.verbose = False
    qp.init(h, g, a, b, c, lo, hi)
    qp.solve()
    assert qp.results.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
    return qp.results.x


def _kkt_residuals(h, g, a, b, c, lo, hi, x) -> tuple[float, float]:
    """(largest constraint violation, largest stationarity residual with the best bound multipliers of the right
    sign, on the rows at their bounds): both zero at the optimum."""
    cx = c @ x
    violation = max(float(np.abs(a @ x - b).max()), float(np.maximum(lo - cx, 0).max()),
                    float(np.maximum(cx - hi, 0).max()))
    grad = h @ x + g
    at_lo, at_hi = np.abs(cx - lo) < 1e-9, np.abs(cx - hi) < 1e-9
    rows = np.vstack([a, c[at_lo], -c[at_hi]])      # grad = a^T y_eq + c_lo^T mu_lo - c_hi^T mu_hi, mu >= 0
    from scipy.optimize import lsq_linear

    bounds_lo = np.concatenate([np.full(a.shape[0], -np.inf), np.zeros(int(at_lo.sum() + at_hi.sum()))])
    fit = lsq_linear(rows.T, grad, bounds=(bounds_lo, np.full(rows.shape[0], np.inf)), tol=1e-14)
    return violation, float(np.abs(rows.T @ fit.x - grad).max())


def test_the_equality_optimum_meets_the_constraint_and_is_stationary():
    rng = np.random.default_rng(0)
    n = 40
    h = _tridiagonal_hessian(n)
    a = rng.uniform(0.0, 0.1, n)
    g = rng.normal(size=(n, 2))
    b = np.array([0.3, -0.2])
    eq = EqualityOptimum(sp.csc_matrix(h))
    eq.set_row(sp.csc_matrix(a[None, :]))
    x = eq.solve(g, b)
    np.testing.assert_allclose(a @ x, b, atol=1e-12)
    for k in range(2):                  # H x + g is parallel to a: the stationarity of the equality problem
        r = h @ x[:, k] + g[:, k]
        np.testing.assert_allclose(r, (r @ a) / (a @ a) * a, atol=1e-10)
        np.testing.assert_allclose(eq.solve(g[:, k], b[k:k + 1]), x[:, k], atol=1e-14)


@pytest.mark.parametrize('seed', range(6))
def test_box_bounds_on_the_variables_give_proxsuite_s_optimum(seed):
    """The split QP: lo <= x <= hi on the first n of n + 1 variables (the last a free slack, as with the soft
    stability constraint), the unconstrained equality optimum outside some bounds."""
    rng = np.random.default_rng(seed)
    n = 60
    h = np.zeros((n + 1, n + 1))
    h[:n, :n] = _tridiagonal_hessian(n)
    h[n, n] = 2.0e4
    centre = np.cumsum(rng.normal(0.0, 0.02, n))
    g = np.concatenate([-2.0 * 0.1 * centre, [0.0]])
    g[0] -= 2.0 * 0.05
    a = np.concatenate([np.exp(-0.05 * np.arange(n)) * 0.05, [1.0]])[None, :]
    b = np.array([float(a[0, :n] @ centre) + rng.uniform(0.02, 0.06)])    # beyond the centres: bounds active
    lo, hi = centre - 0.035, centre + 0.035
    eq = EqualityOptimum(h)
    eq.set_row(a)
    x0 = eq.solve(g, b)
    rows = BoxRows.identity(n)
    assert not within(rows.apply(x0), lo, hi)
    x = active_set_solve(eq.h_inv, g, a, b, rows, lo, hi, x0)
    assert x is not None
    c = np.hstack([np.eye(n), np.zeros((n, 1))])
    np.testing.assert_allclose(x, _proxsuite(h, g, a, b, c, lo, hi), atol=1e-7)
    violation, stationarity = _kkt_residuals(h, g, a, b, c, lo, hi, x)
    assert violation < 1e-9 and stationarity < 1e-8


@pytest.mark.parametrize('seed', range(6))
def test_rotated_box_rows_give_proxsuite_s_optimum(seed):
    """The coupled QP: both axes, each sample's ZMP within a box turned by its own yaw."""
    rng = np.random.default_rng(seed)
    n = 50
    h1 = _tridiagonal_hessian(n)
    h = np.kron(np.eye(2), h1)
    yaw = np.linspace(0.0, rng.uniform(0.3, 1.2), n)
    cos, sin = np.cos(yaw), np.sin(yaw)
    centres = np.column_stack([np.cumsum(0.01 * cos), np.cumsum(0.01 * sin)])
    g = np.concatenate([-0.2 * centres[:, 0], -0.2 * centres[:, 1]])
    q = np.exp(-0.06 * np.arange(n)) * 0.06
    a = np.kron(np.eye(2), q)
    b = a @ g / -0.2 + rng.choice([-1.0, 1.0], 2) * rng.uniform(0.015, 0.025, 2)   # within reach, beyond the centres
    g[0] -= 2.0 * rng.uniform(-0.1, 0.1)       # z_0 off the first box: the first samples on its edges
    g[n] -= 2.0 * rng.uniform(-0.1, 0.1)
    rows = BoxRows.rotated(cos, sin, n)
    c = np.zeros((2 * n, 2 * n))
    c[np.arange(2 * n), rows.columns[:, 0]] += rows.values[:, 0]
    c[np.arange(2 * n), rows.columns[:, 1]] += rows.values[:, 1]
    centre_b = c @ np.concatenate([centres[:, 0], centres[:, 1]])
    lo, hi = centre_b - 0.03, centre_b + 0.03
    eq = EqualityOptimum(h1)
    eq.set_row(q)
    x0 = eq.solve(g.reshape(2, n).T, b).T.ravel()
    np.testing.assert_allclose(rows.apply(x0), c @ x0, atol=1e-14)
    assert not within(rows.apply(x0), lo, hi)
    x = active_set_solve(np.kron(np.eye(2), eq.h_inv), g, a, b, rows, lo, hi, x0)
    assert x is not None
    np.testing.assert_allclose(x, _proxsuite(h, g, a, b, c, lo, hi), atol=1e-7)
    violation, stationarity = _kkt_residuals(h, g, a, b, c, lo, hi, x)
    assert violation < 1e-9 and stationarity < 1e-8


def test_an_infeasible_qp_and_an_unsettled_active_set_give_none():
    n = 30
    h = _tridiagonal_hessian(n)
    a = np.full((1, n), 1.0 / n)
    eq = EqualityOptimum(h)
    eq.set_row(a)
    g = np.zeros(n)
    lo, hi = np.full(n, -0.01), np.full(n, 0.01)
    rows = BoxRows.identity(n)
    far = np.array([0.5])                   # the mean of x at 0.5, every x within 0.01: no point meets both
    assert active_set_solve(eq.h_inv, g, a, far, rows, lo, hi, eq.solve(g, far)) is None
    near = np.array([0.009])
    g2 = -np.linspace(0.0, 0.1, n)          # a QP that needs more than one active-set change
    x0 = eq.solve(g2, near)
    assert not within(x0, lo, hi)
    assert active_set_solve(eq.h_inv, g2, a, near, rows, lo, hi, x0, max_iterations=1) is None
    x = active_set_solve(eq.h_inv, g2, a, near, rows, lo, hi, x0)
    np.testing.assert_allclose(x, _proxsuite(h, g2, a, near, np.eye(n), lo, hi), atol=1e-7)
