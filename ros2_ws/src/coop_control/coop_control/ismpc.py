"""Intrinsically stable MPC for gait generation (paper Sect. VI; Scianca et al., T-RO 2020; Smaldone et al. 2019).

Prediction model: the extended perturbed LIP of :mod:`coop_control.lip` (state com, com velocity, zmp; input
zmp velocity). At each tick ``t_k`` the QP over the control horizon of C samples is

    min  sum_{i=k}^{k+C-1} |zdot^i|^2 + alpha |z^{i+1} - mb^{i+1}|^2
    s.t. -d_z/2 <= R_mb^{i+1}^T (z^{i+1} - mb^{i+1}) <= d_z/2                       (ZMP in the moving box)
         eta int_{t_k}^{t_k+C delta} e^{eta(t_k - tau)} z(tau) dtau = x_u^k - c^k + c_w^k  (stability, per axis)

(the stability condition (3) split at the horizon), with the anticipative tail
``c^k = eta int_{t_k+C delta}^inf e^{eta(t_k-tau)} mb(tau) dtau`` (the moving-box centres beyond the horizon, from
the footstep plan, held on the last footstep after the plan ends) and, for a constant disturbance estimate,
``c_w^k = w_hat / eta^2``.

Implementation (same optimum as the textbook formulation in the ZMP velocities): the QP is written in the ZMP
samples ``z^{k+1..k+C}``, an invertible linear image of the ZMP velocities (``zdot^i = (z^{i+1} - z^i)/delta``).
Then the Hessian is tridiagonal and constant (built once), the moving box is a pair of two-sided bounds per
sample and the stability constraint is one dense row per axis with the exact integral of the piecewise-linear
ZMP. When the box yaw is constant over the horizon the problem is rotated into the box frame and split into
two independent C-variable QPs (x and y); otherwise one coupled 2C-variable QP with rotated box rows is solved.
Both use the ProxSuite sparse backend, warm-started from the shifted previous solution projected into the current
boxes (primal only: the projected primal shift takes the fewest iterations).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import proxsuite
import scipy.sparse as sp

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.footstep import FootstepPlan, GaitParams
from coop_control.lip import ExtendedLip, TimeVaryingStability, time_varying_stability
from coop_control.params import ParameterError, Params, require_choice, require_non_negative, require_positive
from coop_control.rotations import rotation_2d, wrap_angle
from coop_control.step_limits import StepLimits
from coop_control.zmp_qp import BoxRows, EqualityOptimum, ZmpQpCounts, active_set_solve, within

_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
QP_SOLVERS = ('active_set', 'proxsuite')      # MpcParams.qp_solver
_REACH_TOLERANCE_M = 1e-6   # stability sums beyond the reachable set by more than this skip the QP (eps_abs 1e-8)


def _solution(results) -> tuple[np.ndarray | None, str]:
    """A ProxSuite result as (solution, 'solved') or (None, its status name)."""
    if results.info.status == _SOLVED:
        return results.x, 'solved'
    return None, results.info.status.name


@dataclasses.dataclass(frozen=True)
class MpcParams(Params):
    """IS-MPC parameters (paper defaults, Sect. VII: C = 166, d_z = 0.07 x 0.07 m, alpha = 1e3).

    The sampling time delta is the control period, :data:`coop_control.constants.CONTROL_PERIOD_S` (0.01 s as in
    the paper): the agent steps the MPC once per tick and starts the next tick from its state at t_k + delta.
    ``zmp_offset_x_m`` moves the moving box off the sole centre: the G1's ankle axis lies 3.5 cm behind its sole
    centre, and a ZMP nearer the ankle leaves the ankle pitch torque room both ways (the agent sets it from the
    load). ``eps_abs`` is tight because a looser ProxSuite tolerance leaves cost gaps of about 1 %.

    ``stability_slack_weight``: 0 keeps the stability constraint an equality, as in the paper; a positive weight
    adds one slack per axis, ``sum_i q_i z_i + s = b``, with ``weight * s^2`` in the cost, so that a state the boxes
    cannot bring back (a measured state after a push, with the footsteps fixed) still gives the ZMP plan that comes
    nearest to it instead of an infeasible QP (where the constraint can hold, s is below a micrometre at 1e8).

    ``footstep_adaptation_m`` (forward, outward; 0: off, the footsteps are the planner's): the footsteps after the
    current support move as one by a shift d found in the same QP (Scianca et al. make the footsteps decision
    variables of IS-MPC): the moving box and the tail follow d, which costs ``footstep_adaptation_weight`` times the
    ZMP-centre term per sample, stays within these limits (``footstep_adaptation_inward_m`` towards the support
    foot) per solve and, whatever earlier solves moved, keeps ``steps[1]`` in its kinematic region about the support
    (``footstep_region_m``: the planners' d_a around (0, +-ell), Sect. V), and is frozen in the last
    ``footstep_adaptation_until_s`` before the next landing. Only in the split formulation (constant box yaw over
    the horizon; a follower's box yaws sway with the transportation axis, so its horizon is almost never split) and
    with the hard stability constraint. The agent keeps the moved footsteps until ``steps[1]`` lands, whatever its
    planner replans (``Agent._keep_adapted_footsteps``). Off by default: with it on ((0.1, 0.15), 5 cm inward, a
    +-15 cm lateral region) a G1 walking alone falls under the same pushes as without, 62 N towards +y for 0.2 s at
    4 s and 10 N towards -y for 2 s from 1.5 s (it lands its right foot 15 cm further out and falls 1 s later: the
    support after is retimed to 2.4 s, ``AgentParams.support_end_shifts_s``, and the CoM drifts off its sole).
    """

    horizon_samples: int = 166          # C
    zmp_box_x_m: float = 0.07           # d_z,x
    zmp_box_y_m: float = 0.07           # d_z,y
    zmp_centre_weight: float = 1000.0   # alpha
    zmp_offset_x_m: float = 0.0         # box centre ahead of each footstep along its x axis (negative: to the heel)
    tail_time_constants: float = 12.0   # tail integrated over this many 1/eta beyond the horizon, then held
    yaw_tolerance_rad: float = 1e-9     # box yaws within this over the horizon -> x/y split in the box frame
    eps_abs: float = 1e-8               # ProxSuite absolute tolerance
    max_iter: int = 100                 # ProxSuite iterations per solve (warm solves take a few)
    qp_solver: str = 'active_set'       # one of QP_SOLVERS (class docstring)
    stability_slack_weight: float = 0.0  # > 0: the stability constraint is soft (this weight on its violation, m^-2)
    footstep_adaptation_m: tuple[float, float] = (0.0, 0.0)   # next footsteps may move this far (forward, outward)
    footstep_adaptation_inward_m: float = 0.02   # ... and this far towards the support foot
    footstep_adaptation_weight: float = 10.0     # cost of moving them (relative to the ZMP-centre term)
    footstep_adaptation_until_s: float = 0.15    # no adaptation in the last this many seconds before the landing
    footstep_region_m: tuple[float, float] = StepLimits.step_region_m   # d_a: steps[1] about (0, +-ell) of the support

    def validate(self) -> None:
        require_positive(self, 'horizon_samples', 'zmp_box_x_m', 'zmp_box_y_m',
                         'tail_time_constants', 'eps_abs', 'max_iter')
        if self.zmp_centre_weight < 0:
            raise ParameterError('zmp_centre_weight', f'must not be negative, got {self.zmp_centre_weight!r}')
        if self.yaw_tolerance_rad < 0:
            raise ParameterError('yaw_tolerance_rad', f'must not be negative, got {self.yaw_tolerance_rad!r}')
        if self.stability_slack_weight < 0:
            raise ParameterError('stability_slack_weight', f'must not be negative, got {self.stability_slack_weight!r}')
        if len(self.footstep_adaptation_m) != 2 or min(self.footstep_adaptation_m) < 0:
            raise ParameterError('footstep_adaptation_m', f'must be two non-negative lengths, got '
                                 f'{self.footstep_adaptation_m!r}')
        require_non_negative(self, 'footstep_adaptation_inward_m', 'footstep_adaptation_until_s')
        require_positive(self, 'footstep_adaptation_weight', 'footstep_region_m')
        require_choice(self, 'qp_solver', QP_SOLVERS)


@dataclasses.dataclass
class MpcState:
    """Current (measured or reference) planar CoM position (m), CoM velocity (m/s) and ZMP (m), world frame."""

    com_xy: np.ndarray
    com_velocity_xy: np.ndarray
    zmp_xy: np.ndarray


@dataclasses.dataclass
class MpcResult:
    """First input and the LIP integrated one step with it and w_hat (the references for the whole-body QP).

    ``zmp_trajectory`` (C, 2) is the planned ZMP at t_k + delta .. t_k + C delta; ``box_centres`` / ``box_yaws``
    the moving box on the same samples.
    """

    zmp_velocity: np.ndarray        # (2,) m/s, first input
    com: np.ndarray                 # (2,) m at t_k + delta
    com_velocity: np.ndarray        # (2,) m/s
    com_acceleration: np.ndarray    # (2,) m/s^2, eta^2 (com - zmp) + w_hat at t_k + delta
    zmp: np.ndarray                 # (2,) m at t_k + delta
    ok: bool                        # the QP was solved
    fallback: bool                  # the shifted previous solution (or a held ZMP) was used
    status: str
    solve_ms: float
    build_ms: float
    zmp_trajectory: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2)))
    box_centres: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2)))
    box_yaws: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    coupled: bool = False           # the coupled (varying yaw) formulation was used
    footstep_shift_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))  # steps[1:] moved (m)


class _PlanArrays:
    """The footstep plan as arrays (step starts, positions, yaws, and the supports each step leaves); ``rows`` has
    one row per step, ``(prev x, prev y, x - prev x, y - prev y, prev yaw, yaw - prev yaw wrapped)``, for the
    moving box's one gather per tick."""

    def __init__(self, plan: FootstepPlan):
        self.plan = plan
        # rows: plan.previous, then the steps (t_start, x, y, theta)
        table = np.array([(s.t_start_s, s.x, s.y, s.theta) for s in (plan.previous, *plan.steps)])
        self.starts = table[1:, 0]
        self.pos = table[1:, 1:3]
        self.yaw = table[1:, 3]
        self.prev_pos = table[:-1, 1:3]
        self.prev_yaw = table[:-1, 3]
        yaws = table[:, 3].tolist()
        self.dyaw = np.array([wrap_angle(a - b) for a, b in zip(yaws[1:], yaws[:-1], strict=True)])
        self.rows = np.column_stack([self.prev_pos, self.pos - self.prev_pos, self.prev_yaw, self.dyaw])


def _step_index(arrays: _PlanArrays, times_s: np.ndarray) -> np.ndarray:
    """The step whose support (or double support towards it) each time lies in (held on the last one)."""
    j = np.searchsorted(arrays.starts, times_s, side='right') - 1
    np.clip(j, 0, len(arrays.starts) - 1, out=j)
    return j


def _moving_box(arrays: _PlanArrays, times_s: np.ndarray, double_support_s: float) -> tuple[np.ndarray, np.ndarray]:
    j = _step_index(arrays, times_s)
    phase = (times_s - arrays.starts[j]) / double_support_s
    np.minimum(np.maximum(phase, 0.0, out=phase), 1.0, out=phase)       # the sliding fraction, clipped to [0, 1]
    rows = arrays.rows[j]
    centres = rows[:, 0:2] + phase[:, None] * rows[:, 2:4]
    yaws = rows[:, 4] + phase * rows[:, 5]
    return centres, yaws


def moving_box(plan: FootstepPlan, t_s: float, samples: int, timestep_s: float,
               double_support_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Moving-box centres (n, 2) and yaws (n,) at ``t_s + i timestep_s``, i = 0..samples-1 [16].

    During the double support of step j the box slides linearly (centre and yaw) from the support it leaves
    (``plan.support_before(j)``) to ``s_j``; in single support it sits on ``s_j``; past the plan's end it stays
    on the last footstep.
    """
    times = t_s + timestep_s * np.arange(samples)
    return _moving_box(_PlanArrays(plan), times, double_support_s)


def _adaptation_share(arrays: _PlanArrays, times_s: np.ndarray, double_support_s: float) -> np.ndarray:
    """How much of a shift of ``steps[1:]`` the moving-box centre takes at each time: 0 on the current support,
    the sliding fraction in the double support towards ``steps[1]``, 1 from then on."""
    j = _step_index(arrays, times_s)
    phase = np.clip((times_s - arrays.starts[j]) / double_support_s, 0.0, 1.0)
    return np.where(j == 0, 0.0, np.where(j == 1, phase, 1.0))


def _within_region(d_lo: np.ndarray, d_hi: np.ndarray, plan: FootstepPlan, rot: np.ndarray, nominal_y_m: float,
                   region_m: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The shift limits (box frame ``rot``) cut so that ``steps[1]`` moved by d stays in the rectangle ``region_m``
    about ``(0, nominal_y_m)`` of the support (``coop_control.step_limits``); an axis on which the limits cannot
    reach the region (the planner put the step outside it) is not moved."""
    s0, s1 = plan.steps[0], plan.steps[1]
    local = rot.T @ np.array([s1.x - s0.x, s1.y - s0.y])
    half = 0.5 * np.asarray(region_m, dtype=float)
    centre = np.array([0.0, nominal_y_m])
    lo = np.maximum(d_lo, centre - half - local)
    hi = np.minimum(d_hi, centre + half - local)
    closed = lo > hi
    return np.where(closed, 0.0, lo), np.where(closed, 0.0, hi)


def _stability_weights(eta: float, timestep_s: float, samples: int) -> np.ndarray:
    """q with eta int_0^{n delta} e^{-eta s} z(s) ds = sum_i q_i z_i for z piecewise linear on the samples."""
    e = math.exp(-eta * timestep_s)
    a0 = (1.0 - e) / eta
    a1 = (1.0 - e * (1.0 + eta * timestep_s)) / (eta**2 * timestep_s)
    decay = eta * e ** np.arange(samples)
    q = np.zeros(samples + 1)
    q[:-1] += decay * (a0 - a1)
    q[1:] += decay * a1
    return q


class IsMpc:
    """IS-MPC gait generator (paper Sect. VI); :meth:`step` never raises (failures give ``fallback=True``)."""

    def __init__(self, params: MpcParams, gait: GaitParams, eta: float):
        if not (eta > 0 and math.isfinite(eta)):
            raise ParameterError('eta', f'must be positive and finite, got {eta!r}')
        delta = CONTROL_PERIOD_S
        plan_samples = int(math.floor(gait.planned_steps * gait.step_duration_s / delta + 1e-9))
        if params.horizon_samples > plan_samples:
            raise ParameterError('horizon_samples', f'C = {params.horizon_samples} exceeds P = F T_step / delta = '
                                 f'{plan_samples}: the footstep plan must cover the control horizon')
        self.params = params
        self.gait = gait
        self.eta = float(eta)
        self.lip = ExtendedLip(eta, delta)
        n = params.horizon_samples
        self._n = n
        self._half_box = np.array([params.zmp_box_x_m, params.zmp_box_y_m]) / 2.0
        self._tail_n = max(1, math.ceil(params.tail_time_constants / (eta * delta)))
        self._set_constant_eta(self.eta)
        # cost (scaled by delta^2): sum (z_{i+1} - z_i)^2 + alpha delta^2 (z_i - mb_i)^2, z_0 given
        self._w_c = params.zmp_centre_weight * delta**2
        main = np.full(n, 2.0)
        main[-1] = 1.0
        h1 = sp.diags([2.0 * (main + self._w_c), -2.0 * np.ones(n - 1), -2.0 * np.ones(n - 1)], [0, 1, -1],
                      format='csc')
        # per axis the variables are z_1..z_C, then the stability slack s where the constraint is soft
        self._ns = 1 if params.stability_slack_weight > 0 else 0
        ns = self._ns
        if ns:
            h1 = sp.block_diag([h1, sp.csc_matrix([[2.0 * params.stability_slack_weight]])], format='csc')
        self._h1 = h1
        self._a1 = self._stability_matrix()
        self._equality = EqualityOptimum(h1)        # the QPs' optimum where no bound is active (coop_control.zmp_qp)
        self._set_equality_rows()
        self.qp_counts = ZmpQpCounts()
        self._c1 = sp.hstack([sp.identity(n), sp.csc_matrix((n, ns))], format='csc')
        self._c1_rows = BoxRows.identity(n)
        self._h2 = sp.block_diag([h1, h1], format='csc')
        self._h2_inv = np.kron(np.eye(2), self._equality.h_inv)
        self._a2 = sp.block_diag([self._a1, self._a1], format='csc')
        self._stale_rows: set = set()       # QPs whose stability row changed since their last solve
        cols = np.arange(n)
        c2_indices = np.concatenate([np.stack([cols, cols + n], 1).ravel()] * 2)   # rows of each column
        per_axis = np.concatenate([np.full(n, 2), np.zeros(ns, dtype=int)])       # a slack column is empty
        c2_indptr = np.concatenate([[0], np.cumsum(np.concatenate([per_axis, per_axis]))])
        # the coupled QP's rotated box rows: a fixed sparsity, the values (cos, -sin | sin, cos per sample) written
        # in place every tick (CSC data in column order: x columns first, then y columns)
        self._c2 = sp.csc_matrix((np.zeros(4 * n), c2_indices, c2_indptr), shape=(2 * n, 2 * (n + ns)))
        # the coupled QP's vectors, rewritten every tick (ProxSuite copies what it is given)
        self._coupled_mb = np.empty(2 * n)                  # box centres in the box frames, x rows then y rows
        self._coupled_half = np.repeat(self._half_box, n)   # the box's half sizes on the same rows
        self._coupled_g = np.zeros(2 * (n + ns))
        self._coupled_warm = np.zeros(2 * (n + ns))
        self._split_g = np.zeros(n + ns)                    # and the split QPs' (one axis at a time)
        self._split_warm = np.zeros(n + ns)
        self._grid = delta * np.arange(n + self._tail_n + 1)
        # footstep adaptation (dense, one more variable per axis): the parts of its H and C that do not change
        self._adapted_h = np.zeros((n + 1, n + 1))
        self._adapted_c = np.eye(n + 1)
        if max(params.footstep_adaptation_m) > 0.0 and not ns:     # (off with a soft stability constraint)
            self._adapted_h[:n, :n] = h1.toarray()
        self._split_qp: list = [None, None]
        self._coupled_qp = None
        self._plan_arrays: _PlanArrays | None = None
        self.reset()

    # ------------------------------------------------------------------ prediction model (eta along the grid)
    def _set_constant_eta(self, eta: float) -> None:
        """The stability row and tail of a constant eta (the paper's model): ``sum_{i=0..C} q_i z_i`` and
        ``c = sum_j tail_w_j mb_{C+j}``, j = 0..tail_n, in closed form (:func:`_stability_weights`)."""
        delta, n = CONTROL_PERIOD_S, self.params.horizon_samples
        q_h = _stability_weights(eta, delta, n)
        self._q0 = float(q_h[0])
        self._q = q_h[1:].copy()
        tail = _stability_weights(eta, delta, n + self._tail_n)[n:]
        tail[0] -= q_h[n]
        tail[-1] += math.exp(-eta * delta * (n + self._tail_n))   # mb held after the grid
        self._tail_w = tail
        self._eta_now = float(eta)
        self._lip_now = self.lip if eta == self.eta else ExtendedLip(eta, delta)
        self._varying: TimeVaryingStability | None = None
        self._eta_profile_key: tuple | None = (float(eta),)

    def _set_equality_rows(self) -> None:
        """The stability rows (dense, and times H^{-1}) of the split and coupled QP for :mod:`coop_control.zmp_qp`."""
        eq = self._equality
        eq.set_row(self._a1)
        self._eq_split = (eq.row[None, :], eq.h_inv_row[None, :])
        self._eq_coupled = (np.kron(np.eye(2), eq.row), np.kron(np.eye(2), eq.h_inv_row))

    def _stability_matrix(self) -> sp.csc_matrix:
        return sp.csc_matrix(np.concatenate([self._q, np.ones(self._ns)]).reshape(1, -1))

    @property
    def grid_samples(self) -> int:
        """Samples of the prediction grid (the horizon C and the tail): the length of an eta profile."""
        return self._n + self._tail_n

    @property
    def eta_now(self) -> float:
        """eta over the first sample of the prediction model (1/s): the one the next state is integrated with."""
        return self._eta_now

    def set_eta_profile(self, etas: float | np.ndarray | None) -> None:
        """The prediction model's eta on each sample of the grid (:attr:`grid_samples` values, or one for all;
        None: the constructed eta). A constant profile is the paper's LIP (the closed-form stability row and tail,
        bit for bit the MPC built with that eta); a varying one is the time-varying LIP of
        :func:`coop_control.lip.time_varying_stability`, for the stability constraint and the tail alike, eta held at
        its last value beyond the grid. The QPs' stability rows are updated in place (no rebuild; each QP at its
        next solve); an unchanged profile changes nothing."""
        if etas is None:
            etas = self.eta
        e = np.asarray(etas, dtype=float).reshape(-1)
        if e.size == 1:
            e = np.full(self.grid_samples, float(e[0]))
        if e.size != self.grid_samples:
            raise ParameterError('etas', f'need {self.grid_samples} values (horizon and tail), got {e.size}')
        if not (np.all(e > 0) and np.all(np.isfinite(e))):
            raise ParameterError('etas', 'must be positive and finite')
        constant = bool(np.all(e == e[0]))
        key = (float(e[0]),) if constant else tuple(e.tolist())
        if key == self._eta_profile_key:
            return
        if constant:
            self._set_constant_eta(float(e[0]))
        else:
            n = self._n
            tv = time_varying_stability(e, CONTROL_PERIOD_S)
            q_h = np.zeros(n + 1)
            q_h[:-1] += tv.left[:n]
            q_h[1:] += tv.right[:n]
            self._q0 = float(q_h[0])
            self._q = q_h[1:]
            tail = np.zeros(self._tail_n + 1)
            tail[:-1] += tv.left[n:]
            tail[1:] += tv.right[n:]
            tail[-1] += tv.held
            self._tail_w = tail
            self._eta_now = float(e[0])
            self._lip_now = ExtendedLip(self._eta_now, CONTROL_PERIOD_S)
            self._varying = tv
            self._eta_profile_key = key
        # the rows' values in place (one entry per column: CSC data in column order), each QP told before its solve
        n, ns = self._n, self._ns
        self._a1.data[:n] = self._q
        self._a2.data[:n] = self._q
        self._a2.data[n + ns:2 * n + ns] = self._q
        self._set_equality_rows()
        self._stale_rows = {0, 1, 'coupled'}

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Forget the previous solution (warm start and fallback)."""
        self._prev_z: np.ndarray | None = None          # (C, 2) world frame, at t_{k-1} + delta .. + C delta
        self._last_state: np.ndarray | None = None       # (3, 2) reference state of the last tick

    @property
    def horizon_samples(self) -> int:
        return self._n

    # ------------------------------------------------------------------ QP pieces
    def _new_qp(self, n_var: int, n_eq: int, n_in: int):
        qp = proxsuite.proxqp.sparse.QP(n_var, n_eq, n_in)
        qp.settings.eps_abs = self.params.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.params.max_iter
        qp.settings.verbose = False
        qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START
        return qp

    def _solve_axis(self, axis: int, g: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    warm: np.ndarray | None) -> tuple[np.ndarray | None, str]:
        """One axis of the split QP: (its solution, 'solved') or (None, ProxSuite's status). The equality optimum
        where it meets the bounds (:mod:`coop_control.zmp_qp`), else ProxSuite warm-started from ``warm``."""
        if self.params.qp_solver == 'active_set':
            x = self._equality.solve(g, b)
            if within(x[:self._n], lo, hi):
                self.qp_counts.closed_form += 1
                return x, 'solved'
            eq, eq_h_inv = self._eq_split
            x = active_set_solve(self._equality.h_inv, g, eq, b, self._c1_rows, lo, hi, x, eq_h_inv)
            if x is not None:
                self.qp_counts.active_set += 1
                return x, 'solved'
        qp = self._split_qp[axis]
        if qp is None:
            qp = self._new_qp(self._n + self._ns, 1, self._n)
            qp.init(self._h1, g, self._a1, b, self._c1, lo, hi)
            self._split_qp[axis] = qp
        elif axis in self._stale_rows:
            qp.update(A=self._a1, g=g, b=b, l=lo, u=hi)
        else:
            qp.update(g=g, b=b, l=lo, u=hi)
        self._stale_rows.discard(axis)
        qp.solve(warm, None, None)
        self.qp_counts.proxsuite += 1
        return _solution(qp.results)

    def _solve_coupled(self, g: np.ndarray, b: np.ndarray, rows: sp.csc_matrix, lo: np.ndarray, hi: np.ndarray,
                       warm: np.ndarray | None, cos: np.ndarray, sin: np.ndarray) -> tuple[np.ndarray | None, str]:
        """The coupled QP (both axes, rotated box rows), as :meth:`_solve_axis`: the per-axis equality optimum
        where it meets the rotated bounds, else ProxSuite."""
        n = self._n
        m = n + self._ns
        if self.params.qp_solver == 'active_set':
            x = self._equality.solve(g.reshape(2, m).T, b).T.ravel()
            if within(rows @ x, lo, hi):
                self.qp_counts.closed_form += 1
                return x, 'solved'
            eq, eq_h_inv = self._eq_coupled
            x = active_set_solve(self._h2_inv, g, eq, b, BoxRows.rotated(cos, sin, m), lo, hi, x, eq_h_inv)
            if x is not None:
                self.qp_counts.active_set += 1
                return x, 'solved'
        qp = self._coupled_qp
        if qp is None:
            qp = self._new_qp(2 * m, 2, 2 * n)
            qp.init(self._h2, g, self._a2, b, rows, lo, hi)
            self._coupled_qp = qp
        elif 'coupled' in self._stale_rows:
            qp.update(g=g, b=b, A=self._a2, C=rows, l=lo, u=hi)
        else:
            qp.update(g=g, b=b, C=rows, l=lo, u=hi)
        self._stale_rows.discard('coupled')
        qp.solve(warm, None, None)
        self.qp_counts.proxsuite += 1
        return _solution(qp.results)

    def _stability_unreachable(self, rhs: np.ndarray, centres: np.ndarray, cos: np.ndarray, sin: np.ndarray,
                               constant_yaw: bool) -> bool:
        """Whether no ZMP plan inside the moving boxes (centres, yaws given by ``cos``, ``sin``) meets the stability
        constraint sum_i q_i z_i = rhs, decided without the QP: the reachable sums form the zonotope
        sum_i q_i (c_i + R_i [-d, d]), and rhs lies outside it when, along some direction u,
        |u . (rhs - sum_i q_i c_i)| exceeds the support sum_i |q_i| (d_x |u . R_i e_x| + d_y |u . R_i e_y|). The
        directions tried are the box axes of the first sample (``constant_yaw``: the zonotope's facet normals, an
        exact test) or of the first, middle and last samples (a necessary condition: it never calls a reachable sum
        unreachable). A proved infeasible QP costs ProxSuite tens of iterations (30-60 ms here); this test 20-60 us."""
        offset = rhs - self._q @ centres
        hx, hy = self._half_box
        aq = np.abs(self._q)
        n = len(aq)
        for k in ((0,) if constant_yaw else (0, n // 2, n - 1)):
            ck, sk = float(cos[k]), float(sin[k])
            along = float(np.abs(cos * ck + sin * sk) @ aq)     # sum |q_i| |cos(yaw_i - yaw_k)|
            across = float(np.abs(sin * ck - cos * sk) @ aq)    # sum |q_i| |sin(yaw_i - yaw_k)|
            if abs(ck * offset[0] + sk * offset[1]) > hx * along + hy * across + _REACH_TOLERANCE_M:
                return True                                     # beyond reach along the box's x axis
            if abs(-sk * offset[0] + ck * offset[1]) > hx * across + hy * along + _REACH_TOLERANCE_M:
                return True                                     # along its y axis
        return False

    # ------------------------------------------------------------------ tick
    def step(self, t_s: float, state: MpcState, plan: FootstepPlan,
             disturbance_xy: np.ndarray | None = None) -> MpcResult:
        """One IS-MPC tick at ``t_s``; ``disturbance_xy`` is the observer's w_hat (m/s^2), zero when None."""
        t0 = time.perf_counter()
        try:
            return self._step(t0, t_s, state, plan, disturbance_xy)
        except Exception as exc:  # noqa: BLE001 - a tick must never raise
            return self._fallback(t0, 0.0, state, disturbance_xy, f'error: {type(exc).__name__}: {exc}')

    def _step(self, t0: float, t_s: float, state: MpcState, plan: FootstepPlan,
              disturbance_xy: np.ndarray | None) -> MpcResult:
        n, eta = self._n, self._eta_now
        com = np.asarray(state.com_xy, dtype=float)
        vel = np.asarray(state.com_velocity_xy, dtype=float)
        z0 = np.asarray(state.zmp_xy, dtype=float)
        w = np.zeros(2) if disturbance_xy is None else np.asarray(disturbance_xy, dtype=float)
        if not math.isfinite(float(com.sum() + vel.sum() + z0.sum() + w.sum()) + t_s):
            return self._fallback(t0, 0.0, state, disturbance_xy, 'non-finite input')
        if self._plan_arrays is None or self._plan_arrays.plan is not plan:
            self._plan_arrays = _PlanArrays(plan)
        centres, yaws = _moving_box(self._plan_arrays, t_s + self._grid, self.gait.double_support_s)
        offset = self.params.zmp_offset_x_m
        cos_sin = np.cos(yaws), np.sin(yaws)    # of the box yaws on the grid
        if offset:                          # the box centre moved along each box's x axis
            centres[:, 0] += offset * cos_sin[0]
            centres[:, 1] += offset * cos_sin[1]
        mb = centres[1:n + 1]
        yaw_h = yaws[1:n + 1]
        tail_c = self._tail_w @ centres[n:]
        # stability: sum_{i>=1} q_i z_i = x_u - c + c_w - q_0 z_0
        tv = self._varying
        if tv is None:
            rhs = com + vel / eta - tail_c + w / eta**2 - self._q0 * z0
        else:       # the time-varying DCM and disturbance gain (coop_control.lip.TimeVaryingStability)
            rhs = com + tv.dcm_velocity_gain * vel - tail_c + tv.disturbance_gain * w - self._q0 * z0
        split = float(yaw_h.max() - yaw_h.min()) <= self.params.yaw_tolerance_rad
        fixed_boxes = self._ns == 0 and not any(self.params.footstep_adaptation_m)
        if fixed_boxes and self._stability_unreachable(rhs, mb, cos_sin[0][1:n + 1], cos_sin[1][1:n + 1], split):
            return self._fallback(t0, 0.0, state, disturbance_xy, 'infeasible: stability constraint out of reach',
                                  (time.perf_counter() - t0) * 1e3)
        shifted = None
        if self._prev_z is not None:
            shifted = np.vstack([self._prev_z[1:], self._prev_z[-1:]])
        half = self._half_box
        if split:
            yaw = float(yaw_h[0])
            rot = rotation_2d(yaw)
            mb_b = mb @ rot                 # rows R^T mb_i
            z0_b = rot.T @ z0
            rhs_b = rot.T @ rhs
            sol = np.empty((n, 2))
            build_ms = (time.perf_counter() - t0) * 1e3
            t1 = time.perf_counter()
            status = 'solved'
            adapt = self._adaptation(t_s, plan)
            if adapt is not None:
                return self._step_adapted(t0, state, com, vel, z0, w, rot, mb, mb_b, z0_b, rhs_b, yaw_h, adapt, plan)
            g, warm_a = self._split_g, self._split_warm      # slack entries stay zero
            for a in range(2):
                np.multiply(-2.0 * self._w_c, mb_b[:, a], out=g[:n])
                g[0] -= 2.0 * z0_b[a]
                lo, hi = mb_b[:, a] - half[a], mb_b[:, a] + half[a]
                warm = None
                if shifted is not None:
                    np.minimum(np.maximum(shifted @ rot[:, a], lo), hi, out=warm_a[:n])
                    warm = warm_a
                x, solved = self._solve_axis(a, g, rhs_b[a:a + 1], lo, hi, warm)
                if x is None:
                    status = f'axis {a}: {solved}'
                    break
                sol[:, a] = x[:n]
            solve_ms = (time.perf_counter() - t1) * 1e3
            if status != 'solved':
                return self._fallback(t0, solve_ms, state, disturbance_xy, status, build_ms)
            z_world = sol @ rot.T
        else:
            cos, sin = cos_sin[0][1:n + 1], cos_sin[1][1:n + 1]
            rows = self._c2
            rows.data[0:2 * n:2] = cos
            np.negative(sin, out=rows.data[1:2 * n:2])
            rows.data[2 * n::2] = sin
            rows.data[2 * n + 1::2] = cos
            # the box centres in the box frames (x rows, then y rows) and the bounds around them
            mb_b = self._coupled_mb
            mb_b[:n] = cos * mb[:, 0] + sin * mb[:, 1]
            mb_b[n:] = -sin * mb[:, 0] + cos * mb[:, 1]
            lo, hi = mb_b - self._coupled_half, mb_b + self._coupled_half
            m = n + self._ns
            g = self._coupled_g                 # slack entries stay zero
            np.multiply(-2.0 * self._w_c, mb[:, 0], out=g[:n])
            np.multiply(-2.0 * self._w_c, mb[:, 1], out=g[m:m + n])
            g[0] -= 2.0 * z0[0]
            g[m] -= 2.0 * z0[1]
            warm = None
            if shifted is not None:     # shifted previous plan, projected into the current boxes
                bx = np.minimum(np.maximum(cos * shifted[:, 0] + sin * shifted[:, 1], lo[:n]), hi[:n])
                by = np.minimum(np.maximum(-sin * shifted[:, 0] + cos * shifted[:, 1], lo[n:]), hi[n:])
                warm = self._coupled_warm       # slack entries stay zero
                warm[:n] = cos * bx - sin * by
                warm[m:m + n] = sin * bx + cos * by
            build_ms = (time.perf_counter() - t0) * 1e3
            t1 = time.perf_counter()
            x, solved = self._solve_coupled(g, rhs, rows, lo, hi, warm, cos, sin)
            solve_ms = (time.perf_counter() - t1) * 1e3
            if x is None:
                return self._fallback(t0, solve_ms, state, disturbance_xy, f'coupled: {solved}', build_ms)
            z_world = np.stack([x[:n], x[m:m + n]], 1)
        if not np.all(np.isfinite(z_world)):
            return self._fallback(t0, solve_ms, state, disturbance_xy, 'non-finite solution', build_ms)
        self._prev_z = z_world
        result = self._result(np.stack([com, vel, z0]), z_world, w, True, False, 'solved', solve_ms, build_ms, t0)
        result.box_centres = mb
        result.box_yaws = yaw_h
        result.coupled = not split
        return result

    def _adaptation(self, t_s: float, plan: FootstepPlan) -> tuple[np.ndarray, float] | None:
        """(share of a shift of steps[1:] in each horizon sample's box centre, in the tail's c) when the next
        footsteps may move now, else None."""
        p = self.params
        if max(p.footstep_adaptation_m) <= 0.0 or len(plan.steps) < 2 or self._ns:
            return None
        if plan.steps[1].t_start_s - t_s < p.footstep_adaptation_until_s:
            return None
        share = _adaptation_share(self._plan_arrays, t_s + self._grid, self.gait.double_support_s)
        return share[1:self._n + 1], float(self._tail_w @ share[self._n:])

    def _step_adapted(self, t0: float, state: MpcState, com: np.ndarray, vel: np.ndarray, z0: np.ndarray,
                      w: np.ndarray, rot: np.ndarray, mb: np.ndarray, mb_b: np.ndarray, z0_b: np.ndarray,
                      rhs_b: np.ndarray, yaw_h: np.ndarray, adapt: tuple[np.ndarray, float],
                      plan: FootstepPlan) -> MpcResult:
        """The split QP per axis with one more variable: the shift d of the next footsteps (box frame), cost
        ``w_c sum (z_i - mb_i - a_i d)^2 + w_d d^2``, box ``lo <= z - a d <= hi``, stability
        ``sum q_i z_i + a_c d = b`` (the tail moves with them), ``d`` within the adaptation limits."""
        n, p = self._n, self.params
        a, a_tail = adapt
        half = self._half_box
        w_d = p.footstep_adaptation_weight * self._w_c * n
        outward = plan.steps[1].foot.lateral_sign
        d_lo = np.array([-p.footstep_adaptation_m[0], -p.footstep_adaptation_inward_m])
        d_hi = np.array([p.footstep_adaptation_m[0], p.footstep_adaptation_m[1]])
        if outward < 0:
            d_lo[1], d_hi[1] = -p.footstep_adaptation_m[1], p.footstep_adaptation_inward_m
        d_lo, d_hi = _within_region(d_lo, d_hi, plan, rot, outward * self.gait.step_width_m, p.footstep_region_m)
        # the sums the QP reaches per axis: sum q_i mb_i + (sum q_i a_i + a_c) d +- half sum |q_i|, d in its limits
        gain = float(self._q @ a) + a_tail
        spread = float(np.abs(self._q).sum()) * half
        for k in range(2):
            centre = float(self._q @ mb_b[:, k])
            ends = gain * d_lo[k], gain * d_hi[k]
            if not (centre + min(ends) - spread[k] - _REACH_TOLERANCE_M <= rhs_b[k]
                    <= centre + max(ends) + spread[k] + _REACH_TOLERANCE_M):
                return self._fallback(t0, 0.0, state, w, f'infeasible: adapted axis {k} out of reach',
                                      (time.perf_counter() - t0) * 1e3)
        H, C = self._adapted_h.copy(), self._adapted_c.copy()
        H[:n, n] = H[n, :n] = -2.0 * self._w_c * a
        H[n, n] = 2.0 * self._w_c * float(a @ a) + 2.0 * w_d
        A = np.concatenate([self._q, [a_tail]]).reshape(1, -1)
        C[:n, n] = -a
        sol = np.empty((n, 2))
        shift_b = np.zeros(2)
        build_ms = (time.perf_counter() - t0) * 1e3
        t1 = time.perf_counter()
        for k in range(2):
            g = np.zeros(n + 1)
            g[:n] = -2.0 * self._w_c * mb_b[:, k]
            g[0] -= 2.0 * z0_b[k]
            g[n] = 2.0 * self._w_c * float(a @ mb_b[:, k])
            lo = np.concatenate([mb_b[:, k] - half[k], [d_lo[k]]])
            hi = np.concatenate([mb_b[:, k] + half[k], [d_hi[k]]])
            qp = proxsuite.proxqp.dense.QP(n + 1, 1, n + 1)
            qp.settings.eps_abs, qp.settings.eps_rel, qp.settings.verbose = 1e-6, 0.0, False
            qp.settings.max_iter = 10 * p.max_iter
            qp.init(H, g, A, rhs_b[k:k + 1], C, lo, hi)
            qp.solve()
            if qp.results.info.status != _SOLVED:
                return self._fallback(t0, (time.perf_counter() - t1) * 1e3, state, w,
                                      f'adapted axis {k}: {qp.results.info.status.name}', build_ms)
            sol[:, k] = qp.results.x[:n]
            shift_b[k] = qp.results.x[n]
        solve_ms = (time.perf_counter() - t1) * 1e3
        z_world = sol @ rot.T
        shift = rot @ shift_b
        self._prev_z = z_world
        result = self._result(np.stack([com, vel, z0]), z_world, w, True, False, 'solved', solve_ms, build_ms, t0)
        result.box_centres = mb + a[:, None] * shift[None, :]
        result.box_yaws = yaw_h
        result.footstep_shift_xy = shift
        return result

    def _result(self, state3: np.ndarray, z_world: np.ndarray, w: np.ndarray, ok: bool, fallback: bool, status: str,
                solve_ms: float, build_ms: float, t0: float) -> MpcResult:
        delta = CONTROL_PERIOD_S
        u = (z_world[0] - state3[2]) / delta
        nxt = self._lip_now.step(state3, u, w)
        self._last_state = nxt
        acc = self._eta_now**2 * (nxt[0] - nxt[2]) + w
        if not ok:
            build_ms = (time.perf_counter() - t0) * 1e3 - solve_ms
        return MpcResult(zmp_velocity=u, com=nxt[0].copy(), com_velocity=nxt[1].copy(), com_acceleration=acc,
                         zmp=nxt[2].copy(), ok=ok, fallback=fallback, status=status, solve_ms=solve_ms,
                         build_ms=build_ms, zmp_trajectory=z_world)

    def _fallback(self, t0: float, solve_ms: float, state: MpcState, disturbance_xy: np.ndarray | None,
                  status: str, build_ms: float = 0.0) -> MpcResult:
        """Use the shifted previous solution (or hold the ZMP) from the given state, or from the last reference
        state when the given one is not finite; the result is always finite."""
        try:
            state3 = np.stack([np.asarray(state.com_xy, dtype=float), np.asarray(state.com_velocity_xy, dtype=float),
                               np.asarray(state.zmp_xy, dtype=float)]).reshape(3, 2)
        except Exception:  # noqa: BLE001
            state3 = np.full((3, 2), np.nan)
        if not np.all(np.isfinite(state3)):
            state3 = self._last_state.copy() if self._last_state is not None else np.zeros((3, 2))
        try:
            w = np.zeros(2) if disturbance_xy is None else np.asarray(disturbance_xy, dtype=float).reshape(2)
        except Exception:  # noqa: BLE001
            w = np.zeros(2)
        if not np.all(np.isfinite(w)):
            w = np.zeros(2)
        if self._prev_z is not None:
            z_world = np.vstack([self._prev_z[1:], self._prev_z[-1:]])
        else:
            z_world = np.repeat(state3[2][None, :], self._n, axis=0)
        self._prev_z = z_world
        return self._result(state3, z_world, w, False, True, status, solve_ms, build_ms, t0)
