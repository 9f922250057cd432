"""The IS-MPC's ZMP QP without ProxSuite: in closed form where no moving-box bound is active, by an active-set
iteration where some are.

Each QP of :class:`coop_control.ismpc.IsMpc` (paper Sect. VI) is, per axis, ``min 1/2 z^T H z + g^T z`` subject to
the stability constraint ``a^T z = b`` and the moving-box bounds on z. H is the same every tick and ``a`` changes
only with the prediction model's eta profile, so the optimum of the equality-constrained problem,

    z* = -H^{-1} (g + a y),   y = -(b + a^T H^{-1} g) / (a^T H^{-1} a),

costs one matrix-vector product with the stored ``H^{-1}``. Where ``z*`` meets every bound it is the QP's optimum
(the KKT conditions hold with zero bound multipliers). Where it does not, :func:`active_set_solve` holds the violated
bounds as equalities and iterates on the active set (a primal-dual active-set method: add what the solution
violates, release what pulls the wrong way) with the same stored inverse, and returns only a point that meets the
KKT conditions; what it cannot settle goes to ProxSuite. The coupled QP of a turning horizon has the same per-axis
cost and stability rows (its rotated box rows couple the axes), so its equality optimum is the per-axis one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse as sp


@dataclasses.dataclass
class ZmpQpCounts:
    """How the IS-MPC's QPs were solved: ``closed_form`` (no bound active), ``active_set`` (bounds active, settled
    by :func:`active_set_solve`) and ``proxsuite`` (the rest)."""

    closed_form: int = 0
    active_set: int = 0
    proxsuite: int = 0


class EqualityOptimum:
    """``argmin 1/2 z^T H z + g^T z`` s.t. ``a^T z = b`` for a fixed positive definite H, one row ``a`` per axis
    (the IS-MPC's stability row, with its slack entry where the constraint is soft)."""

    def __init__(self, hessian: sp.spmatrix | np.ndarray):
        h = hessian.toarray() if sp.issparse(hessian) else np.asarray(hessian, dtype=float)
        self._h_inv = np.linalg.inv(h)
        self._row: np.ndarray | None = None
        self._h_inv_row = np.zeros(h.shape[0])
        self._row_gain = 1.0

    @property
    def h_inv(self) -> np.ndarray:
        """The stored ``H^{-1}`` (do not modify)."""
        return self._h_inv

    @property
    def row(self) -> np.ndarray:
        """The equality row ``a`` (m)."""
        return self._row

    @property
    def h_inv_row(self) -> np.ndarray:
        """``H^{-1} a`` (m)."""
        return self._h_inv_row

    def set_row(self, row: sp.spmatrix | np.ndarray) -> None:
        """The equality row ``a`` (a 1 x m matrix or an m-vector); kept until the next call."""
        a = (row.toarray() if sp.issparse(row) else np.asarray(row, dtype=float)).reshape(-1)
        self._row = a.copy()
        self._h_inv_row = self._h_inv @ a
        self._row_gain = float(a @ self._h_inv_row)

    def solve(self, g: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The optimum for the linear terms ``g`` (m, or m x k: one column per axis) and right sides ``b`` (k)."""
        if self._row is None:
            raise RuntimeError('EqualityOptimum.solve before set_row')
        h_inv_g = self._h_inv @ g
        y = -(np.asarray(b, dtype=float).reshape(-1) + self._row @ h_inv_g) / self._row_gain
        if h_inv_g.ndim == 1:
            return -(h_inv_g + self._h_inv_row * y[0])
        return -(h_inv_g + np.outer(self._h_inv_row, y))


def within(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Every value within its bounds (no tolerance: a point on a bound counts as within)."""
    return bool(np.all(values >= lo) and np.all(values <= hi))


ACTIVE_SET_MAX_ITERATIONS = 12
KKT_TOLERANCE = 1e-9       # m: bound violation accepted at the end; multipliers of the wrong sign by more than this


@dataclasses.dataclass
class BoxRows:
    """Inequality rows of at most two entries each (a moving box's bounds on one sample's ZMP):
    row i is ``values[i, 0] x[columns[i, 0]] + values[i, 1] x[columns[i, 1]]``."""

    columns: np.ndarray     # (p, 2) int
    values: np.ndarray      # (p, 2)

    @classmethod
    def identity(cls, n: int) -> BoxRows:
        """Rows ``x_0 .. x_{n-1}`` (the split QP's bounds, in the box frame)."""
        return cls(np.repeat(np.arange(n)[:, None], 2, axis=1), np.column_stack([np.ones(n), np.zeros(n)]))

    @classmethod
    def rotated(cls, cos: np.ndarray, sin: np.ndarray, y_offset: int) -> BoxRows:
        """Rows of the coupled QP (x_i at column i, y_i at column ``y_offset + i``): first the box-x rows
        ``cos_i x_i + sin_i y_i``, then the box-y rows ``-sin_i x_i + cos_i y_i``."""
        i = np.arange(len(cos))
        cols = np.column_stack([i, i + y_offset])
        return cls(np.vstack([cols, cols]), np.vstack([np.column_stack([cos, sin]), np.column_stack([-sin, cos])]))

    def apply(self, x: np.ndarray) -> np.ndarray:
        """The rows times a vector x."""
        return self.values[:, 0] * x[self.columns[:, 0]] + self.values[:, 1] * x[self.columns[:, 1]]

    def times(self, rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
        """Rows ``rows`` (indices) times a matrix (its rows: the columns' rows of ``matrix``)."""
        c, v = self.columns[rows], self.values[rows]
        return v[:, 0:1] * matrix[c[:, 0]] + v[:, 1:2] * matrix[c[:, 1]]


def active_set_solve(h_inv: np.ndarray, g: np.ndarray, equality: np.ndarray, b: np.ndarray, rows: BoxRows,
                     lo: np.ndarray, hi: np.ndarray, x: np.ndarray, equality_h_inv: np.ndarray | None = None,
                     max_iterations: int = ACTIVE_SET_MAX_ITERATIONS) -> np.ndarray | None:
    """``argmin 1/2 x^T H x + g^T x`` s.t. ``equality x = b`` (dense rows), ``lo <= rows x <= hi``, from the
    equality optimum ``x`` (``equality_h_inv``: ``equality H^{-1}``, when the caller keeps it); None where the active
    set does not settle within ``max_iterations`` or the active rows and the equalities are dependent (an
    infeasible QP among them).

    Each iteration holds the active rows at their bounds, ``K = [equality; rows_A]``, and solves the KKT system
    through the Schur complement ``K H^{-1} K^T y = -(r + K H^{-1} g)``, ``x = -H^{-1} (g + K^T y)``; a lower bound
    whose multiplier y is positive or an upper bound whose y is negative is released, a row the new x violates is
    added. The point returned meets the equalities, every bound and every sign within :data:`KKT_TOLERANCE`: it
    is the optimum.
    """
    n_eq = equality.shape[0]
    h_inv_g = h_inv @ g
    eq_h_inv = equality @ h_inv if equality_h_inv is None else equality_h_inv
    cx = rows.apply(x)
    at_lo, at_hi = cx < lo, cx > hi
    for _ in range(max_iterations):
        active = np.flatnonzero(at_lo | at_hi)
        kh = np.vstack([eq_h_inv, rows.times(active, h_inv)])     # K H^{-1} (H symmetric)
        schur = np.hstack([kh @ equality.T, rows.times(active, kh.T).T])
        r = np.concatenate([b, np.where(at_lo[active], lo[active], hi[active])])
        try:
            y = np.linalg.solve(schur, -(r + kh @ g))
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(y)):
            return None
        x = -(h_inv_g + kh.T @ y)
        cx = rows.apply(x)
        y_rows = y[n_eq:]
        keep = np.where(at_lo[active], y_rows <= KKT_TOLERANCE, y_rows >= -KKT_TOLERANCE)
        new_lo, new_hi = cx < lo - KKT_TOLERANCE, cx > hi + KKT_TOLERANCE
        new_lo[active] = at_lo[active] & keep
        new_hi[active] = at_hi[active] & keep
        if np.array_equal(new_lo, at_lo) and np.array_equal(new_hi, at_hi):
            meets = within(cx, lo - KKT_TOLERANCE, hi + KKT_TOLERANCE)
            return x if meets and np.all(np.abs(equality @ x - b) <= KKT_TOLERANCE) else None
        at_lo, at_hi = new_lo, new_hi
    return None
