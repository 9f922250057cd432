"""Follower footstep planner (paper Sect. V): hand error PID, transportation axis, footstep QP.

Sign convention (checked against the physics, not the typesetting): the admittance (Sect. IV)
moves a hand *towards* the force the object applies on it, so when the leader pulls, ``r - r_bar``
points where the follower must go. We therefore use the hand **displacement**
``e_h = ((r_l - r_bar_l) + (r_r - r_bar_r)) / 2`` (xy of F), the opposite of the paper's printed
``r_bar - r``: with the printed sign and positive gains the follower would step away from the pull.

* ``Delta p = kp e_h + kd de_h/dt + ki int e_h`` per axis (derivative low-pass filtered, integral
  bounded: ``|ki int e_h| <= integral_limit_m``, anti-windup). The integral keeps a steady gait once
  ``e_h`` has returned to zero at constant transport speed.
* ``Delta theta``: angle from F's x axis of the transportation axis, the line through F's origin
  normal to the segment joining the hands' ground projections; when both projections coincide at P
  (Fig. 3 right), the line through P and F's origin. Which case applies is a property of the grasp:
  the *reference* hands closer than ``degenerate_epsilon_m`` (one handle held with both hands). The
  current admittance positions cannot decide it: on one handle the two admittances drift centimetres
  apart under the internal (squeeze) force, and the normal to that short, arbitrary segment would flip
  by up to +-pi/2 from tick to tick. By default measured relative to the axis of the reference hands
  (zero for symmetric references, as in the paper).
* Degenerate case only (an extension, not in the paper): forces at one point carry no yaw moment, so
  the hands feel nothing but the pull along the object; turning about F's origin also swings P into
  the curve by ``|P| Delta theta`` each step, and the follower trails inside like a pinned trailer.
  The turn is made about a pivot C on the reference axis, ``pivot_beyond_grasp_m`` beyond P
  (nominally the carried object's middle): the nominal displacement gains ``(I - R(Delta theta)) C``
  (in F), the rigid-body ``omega x r`` of the carried point (:func:`pivot_shift`). With
  ``pivot_regular_grasp`` (an extension for long objects carried by more than two) the regular case turns
  about that pivot too: a carrier at one end of a long table, its object's middle ``pivot_beyond_grasp_m``
  ahead, then swings out of the curve as the rigid body's end does, instead of trailing inside it.
  With ``pivot_window_steps`` the pivot shift takes Delta theta averaged over the last that many steps
  (:class:`WindowMean`; 2 = one gait cycle) instead of this tick's: walking, the hands' axis sways in F
  at the gait frequency (about +-0.045 rad, measured on the stretcher's front follower), which the pivot
  ``pivot_beyond_grasp_m`` = 1.1 m away would turn into +-0.06 m of lateral step target, more than the
  +-0.05 m the step region leaves; a turn's yaw lag survives the average.
* QP: ``min sum_j || p_j - p_{j-1} - R_j (Delta p + (0, +-ell)) ||^2`` over ``p_1..p_F`` (Delta p plus the
  pivot shift above in the degenerate case) with
  ``R_1 = R_F``, ``R_j = R_F R(Delta theta)`` (j >= 2), kinematic rectangles
  ``R_j^T (p_j - p_{j-1}) in (0, +-ell) +- d_a / 2`` and circles ``||p_j - p_o|| >= rho + margin``.
  Substituting ``u_j = R_j^T (p_j - p_{j-1})`` makes the problem without obstacles separable: its
  exact solution is ``u_j = clip(Delta p + (0, +-ell))`` (closed form, used whenever it clears every
  obstacle, since it is then also the optimum of the full problem); otherwise CasADi + IPOPT solves
  the nonconvex problem, built once with a fixed number of obstacle slots (parameters; unused slots
  far away), warm-started from the previous plan.
* Orientations: ``steps[1]`` is rotated by ``Delta theta`` from the support foot, ``steps[2..F]`` share
  ``steps[1]``'s orientation. ``steps[1]`` is frozen once its swing passed ``freeze_swing_fraction``.

:meth:`FollowerFootstepPlanner.update` never raises: on any failure it returns the previous plan
shifted and extended by stepping in place, sets ``last_status`` and counts ``failures``.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import time
from collections.abc import Sequence

import casadi as ca
import numpy as np

from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, shift_plan
from coop_control.local_frame import LocalFrame
from coop_control.obstacles import Obstacle, planner_circles
from coop_control.params import Params, require_non_negative, require_positive
from coop_control.rotations import rotation_2d, wrap_angle
from coop_control.step_limits import StepLimits, fixed_prefix

_FAR_M = 100.0      # where unused obstacle slots are parked, from the support foot


@dataclasses.dataclass(frozen=True)
class FollowerPlannerParams(Params):
    """Paper defaults: PID x (1, 0.1, 0.1), y (1.2, 0.15, 0.05); the step limits (d_a = 0.4 x 0.1 m, the bound on
    |Delta theta|) in ``limits``. ``pivot_beyond_grasp_m``: in the degenerate case the turn is about the point this
    far beyond P (0: about P; nominally the object's half length)."""

    kp: tuple[float, float] = (1.0, 1.2)
    kd: tuple[float, float] = (0.1, 0.15)
    ki: tuple[float, float] = (0.1, 0.05)
    derivative_cutoff_hz: float = 2.0                 # low-pass on de_h/dt
    integral_limit_m: tuple[float, float] = (0.2, 0.05)   # bound on |ki int e_h| (anti-windup)
    limits: StepLimits = dataclasses.field(default_factory=StepLimits)
    degenerate_epsilon_m: float = 0.02               # reference hands closer than this: degenerate axis
    pivot_beyond_grasp_m: float = 0.5                # degenerate case: pivot this far beyond P
    pivot_regular_grasp: bool = False                # the regular case turns about the same pivot
    pivot_window_steps: int = 0                      # pivot shift from Delta theta averaged over this many steps
    relative_axis: bool = True                       # Delta theta relative to the reference hands' axis
    obstacle_slots: int = 8                          # obstacles handled by the NLP (nearest first)
    ipopt_max_iter: int = 60
    ipopt_tol: float = 1e-6

    def validate(self) -> None:
        require_non_negative(self, 'kp', 'kd', 'ki', 'pivot_beyond_grasp_m', 'pivot_window_steps')
        require_positive(self, 'derivative_cutoff_hz', 'integral_limit_m', 'degenerate_epsilon_m', 'obstacle_slots',
                         'ipopt_max_iter', 'ipopt_tol')


def transportation_angle(r_left_xy: np.ndarray, r_right_xy: np.ndarray, epsilon_m: float = 0.02,
                         degenerate: bool | None = None) -> float:
    """Delta theta (rad): orientation in F of the transportation axis (Sect. V, Fig. 3).

    Regular case: the normal to the segment right -> left hand, pointing forward (``atan2(-dx, dy)``);
    it is 0 for hands side by side ahead of the robot. Degenerate case (at P = the hands' midpoint):
    the angle of the line from F's origin to P. ``degenerate`` chooses the case; None decides from
    these projections (closer than ``epsilon_m``).
    """
    left = np.asarray(r_left_xy, dtype=float)[:2]
    right = np.asarray(r_right_xy, dtype=float)[:2]
    d = left - right
    if degenerate is None:
        degenerate = math.hypot(d[0], d[1]) < epsilon_m
    if degenerate:
        p = 0.5 * (left + right)
        return math.atan2(p[1], p[0])
    return math.atan2(-d[0], d[1])


def pivot_shift(p_ref_xy: np.ndarray, delta_theta_rad: float, beyond_m: float) -> np.ndarray:
    """Shift of F's origin (m, in F) that makes a turn by Delta theta a rotation about the pivot C.

    C lies on the reference transportation axis ``beyond_m`` past the grasp point ``p_ref_xy`` (the
    reference hands' P); the shift is ``(I - R(Delta theta)) C``. With ``beyond_m = 0`` the hands stay
    where they are; a rotation about F's origin (the paper's R_j, shift 0) swings P into the turn.
    """
    p = np.asarray(p_ref_xy, dtype=float)[:2]
    dist = math.hypot(p[0], p[1])
    if dist < 1e-9:
        return np.zeros(2)
    c = p * (1.0 + beyond_m / dist)
    return c - rotation_2d(delta_theta_rad) @ c


class WindowMean:
    """Mean of a signal over the last ``window_s`` seconds of samples (all of them while fewer have come)."""

    def __init__(self, window_s: float):
        self.window_s = float(window_s)
        self._samples: collections.deque[tuple[float, float]] = collections.deque()
        self._sum = 0.0

    def update(self, t_s: float, value: float) -> float:
        self._samples.append((float(t_s), float(value)))
        self._sum += float(value)
        while self._samples[0][0] <= t_s - self.window_s:
            self._sum -= self._samples.popleft()[1]
        return self._sum / len(self._samples)


class HandErrorPid:
    """``Delta p = kp e + kd de/dt + ki int e`` per axis; filtered derivative, bounded integral term."""

    def __init__(self, kp: Sequence[float], kd: Sequence[float], ki: Sequence[float],
                 integral_limit_m: Sequence[float], derivative_cutoff_hz: float = 2.0):
        self.kp, self.kd, self.ki = (np.asarray(g, dtype=float) for g in (kp, kd, ki))
        self.integral_limit_m = np.asarray(integral_limit_m, dtype=float)
        self.derivative_cutoff_hz = float(derivative_cutoff_hz)
        # the gains per axis as floats, and the bound of the integral (|ki int e| <= limit; none where ki = 0)
        self._kp, self._kd, self._ki = (np.broadcast_to(g, (2,)).tolist() for g in (self.kp, self.kd, self.ki))
        limits = np.broadcast_to(self.integral_limit_m, (2,)).tolist()
        self._integral_bound = [lim / ki if ki > 0 else math.inf for lim, ki in zip(limits, self._ki, strict=True)]
        self.reset()

    @classmethod
    def from_params(cls, params: FollowerPlannerParams) -> HandErrorPid:
        return cls(params.kp, params.kd, params.ki, params.integral_limit_m, params.derivative_cutoff_hz)

    def reset(self) -> None:
        self.integral = np.zeros(2)       # int e dt (m s)
        self.derivative = np.zeros(2)     # filtered de/dt (m/s)
        self.output = np.zeros(2)         # Delta p (m)
        self._last_error: list[float] | None = None

    def update(self, error_xy: np.ndarray, timestep_s: float) -> np.ndarray:
        # per axis in plain floats (2-vectors: numpy's per-call cost dominates)
        e = np.asarray(error_xy, dtype=float)[:2].tolist()
        dt = max(float(timestep_s), 1e-6)
        derivative, integral, output = self.derivative.tolist(), self.integral.tolist(), [0.0, 0.0]
        a = math.exp(-2.0 * math.pi * self.derivative_cutoff_hz * dt) if self._last_error is not None else 0.0
        for k in range(2):
            if self._last_error is not None:
                derivative[k] = a * derivative[k] + (1.0 - a) * (e[k] - self._last_error[k]) / dt
            bound = self._integral_bound[k]
            integral[k] = min(max(integral[k] + e[k] * dt, -bound), bound)
            output[k] = self._kp[k] * e[k] + self._kd[k] * derivative[k] + self._ki[k] * integral[k]
        self._last_error = e
        self.derivative, self.integral, self.output = np.array(derivative), np.array(integral), np.array(output)
        return self.output.copy()


class _FootstepNlp:
    """The obstacle-aware footstep problem, built once (F steps, N obstacle slots)."""

    def __init__(self, steps: int, slots: int, max_iter: int, tol: float):
        self.steps, self.slots = steps, slots
        x = ca.SX.sym('p', 2 * steps)
        p0 = ca.SX.sym('p0', 2)
        rot = ca.SX.sym('rot', 4)            # cos, sin of R_1; cos, sin of R_j (j >= 2)
        targets = ca.SX.sym('t', 2 * steps)  # R_j (Delta p +- (0, ell)), world
        obs = ca.SX.sym('o', 3 * slots)      # x, y, rho + margin
        cost = 0
        kin = []
        circles = []
        prev = p0
        for j in range(steps):
            pj = x[2 * j:2 * j + 2]
            d = pj - prev
            cost += ca.sumsqr(d - targets[2 * j:2 * j + 2])
            c, s = (rot[0], rot[1]) if j == 0 else (rot[2], rot[3])
            kin += [c * d[0] + s * d[1], -s * d[0] + c * d[1]]       # R_j^T d
            for k in range(slots):
                o = obs[3 * k:3 * k + 3]
                circles.append((pj[0] - o[0]) ** 2 + (pj[1] - o[1]) ** 2 - o[2] ** 2)
            prev = pj
        opts = {'ipopt.print_level': 0, 'print_time': False, 'ipopt.sb': 'yes', 'ipopt.max_iter': max_iter,
                'ipopt.tol': tol, 'ipopt.acceptable_tol': 1e-4, 'ipopt.mu_strategy': 'adaptive',
                'ipopt.warm_start_init_point': 'yes', 'ipopt.warm_start_bound_push': 1e-6,
                'ipopt.warm_start_mult_bound_push': 1e-6, 'ipopt.warm_start_slack_bound_push': 1e-6,
                'ipopt.mu_init': 1e-4}
        self.solver = ca.nlpsol('footsteps', 'ipopt',
                                {'x': x, 'p': ca.vertcat(p0, rot, targets, obs), 'f': cost,
                                 'g': ca.vertcat(*kin, *circles)}, opts)


class FollowerFootstepPlanner:
    """Reactive footstep planner of the follower (module doc). Call :meth:`update` every control tick."""

    def __init__(self, params: FollowerPlannerParams, gait: GaitParams, obstacles: Sequence[Obstacle] = ()):
        self.params, self.gait = params, gait
        self.obstacles: tuple[Obstacle, ...] = tuple(obstacles)
        self.pid = HandErrorPid.from_params(params)
        self.delta_p = np.zeros(2)
        self.delta_theta = 0.0
        self.hand_error = np.zeros(2)
        self.pivot_shift_m = np.zeros(2)
        self.pivot_theta = 0.0            # the Delta theta the pivot shift turns by (rad)
        self._pivot_mean = WindowMean(params.pivot_window_steps * gait.step_duration_s)
        self.last_solve_ms = 0.0
        self.last_status = 'init'
        self.last_used_nlp = False
        self.failures = 0
        self._warm: tuple[float, tuple[int, ...], np.ndarray, np.ndarray] | None = None
        self._nlp = _FootstepNlp(gait.planned_steps, params.obstacle_slots, params.ipopt_max_iter, params.ipopt_tol)

    def update(self, t_s: float, current: FootstepPlan, r_left_local: np.ndarray, r_right_local: np.ndarray,
               r_ref_left_local: np.ndarray, r_ref_right_local: np.ndarray, frame: LocalFrame | None,
               timestep_s: float) -> FootstepPlan:
        """Hand positions and references in F (3D or xy) -> new plan. ``frame`` is informative only:
        ``R_F`` is taken from the plan's support foot, which defines F."""
        try:
            r_l, r_r = (np.asarray(v, dtype=float)[:2] for v in (r_left_local, r_right_local))
            b_l, b_r = (np.asarray(v, dtype=float)[:2] for v in (r_ref_left_local, r_ref_right_local))
            if not all(math.isfinite(x) for v in (r_l, r_r, b_l, b_r) for x in v.tolist()):
                raise ValueError('non-finite hand position')
            self.hand_error = 0.5 * ((r_l - b_l) + (r_r - b_r))
            self.delta_p = self.pid.update(self.hand_error, timestep_s)
            # the grasp (the reference hands), not this tick's hands, decides the case (module doc)
            degenerate = bool(np.hypot(*(b_l - b_r)) < self.params.degenerate_epsilon_m)
            angle = transportation_angle(r_l, r_r, degenerate=degenerate)
            if self.params.relative_axis:
                angle = wrap_angle(angle - transportation_angle(b_l, b_r, degenerate=degenerate))
            lim = self.params.limits.max_step_rotation_rad
            self.delta_theta = float(np.clip(angle, -lim, lim))
            self.pivot_theta = (self._pivot_mean.update(t_s, self.delta_theta) if self.params.pivot_window_steps
                                else self.delta_theta)
            self.pivot_shift_m = (pivot_shift(0.5 * (b_l + b_r), self.pivot_theta, self.params.pivot_beyond_grasp_m)
                                  if degenerate or self.params.pivot_regular_grasp else np.zeros(2))
        except Exception as exc:  # a control tick must not raise
            return self._fallback(current, t_s, f'bad input: {exc}')
        t0 = time.perf_counter()
        try:
            plan = self._plan(t_s, current)
        except Exception as exc:
            plan = self._fallback(current, t_s, f'error: {exc}')
        self.last_solve_ms = 1e3 * (time.perf_counter() - t0)
        return plan

    def _fallback(self, current: FootstepPlan, t_s: float, status: str) -> FootstepPlan:
        self.failures += 1
        self.last_status = f'fallback ({status})'
        try:
            return extend_in_place(shift_plan(current, t_s), self.gait.planned_steps)
        except Exception:
            return current

    def _plan(self, t_s: float, current: FootstepPlan) -> FootstepPlan:
        gait, lim = self.gait, self.params.limits
        n = gait.planned_steps
        shifted = shift_plan(current, t_s)
        keep = fixed_prefix(shifted, t_s, gait.double_support_s, lim.freeze_swing_fraction)
        s0 = shifted.steps[0]
        theta1 = wrap_angle(s0.theta + self.delta_theta) if keep == 1 else shifted.steps[1].theta
        feet = [s0.foot.other if j % 2 == 0 else s0.foot for j in range(n)]      # foot of p_1..p_F
        lateral = [f.lateral_sign * gait.step_width_m for f in feet]          # (0, +-ell) of each step
        half_x, half_y = 0.5 * lim.step_region_m[0], 0.5 * lim.step_region_m[1]
        shift_x, shift_y = (self.delta_p + self.pivot_shift_m).tolist()       # Delta p (+ pivot)
        # the closed-form optimum in plain floats: u_j = (0, +-ell) + clip(Delta p, -d_a/2, d_a/2),
        # p_j = p_{j-1} + R_j u_j
        cos_sin = [(math.cos(s0.theta), math.sin(s0.theta))] + [(math.cos(theta1), math.sin(theta1))] * (n - 1)
        positions_list = []
        prev_x, prev_y = s0.x, s0.y
        for j in range(n):
            if j == 0 and keep == 2:
                prev_x, prev_y = shifted.steps[1].x, shifted.steps[1].y
            else:
                c, sn = cos_sin[j]
                ux = min(max(shift_x, -half_x), half_x)
                uy = lateral[j] + min(max((shift_y + lateral[j]) - lateral[j], -half_y), half_y)
                prev_x, prev_y = prev_x + (c * ux - sn * uy), prev_y + (sn * ux + c * uy)
            positions_list.append((prev_x, prev_y))
        positions = np.array(positions_list)
        circles = self._circles()
        status = 'closed_form'
        self.last_used_nlp = False
        if circles.size and _violates(positions, circles, 1e-6):
            rots = [rotation_2d(s0.theta)] + [rotation_2d(theta1)] * (n - 1)
            nominal_local = (self.delta_p + self.pivot_shift_m)[None, :] + np.array([[0.0, y] for y in lateral])
            targets = np.stack([rots[j] @ nominal_local[j] for j in range(n)])
            guess = self._warm_start(shifted, positions, circles)
            solved = self._solve_nlp(s0, rots, targets, circles, guess, keep, shifted)
            self.last_used_nlp = True
            if solved is None:
                return self._fallback(current, t_s, self.last_status)
            positions, status = solved
        self.last_status = status
        steps = list(shifted.steps[:1])
        for j in range(n):
            prev_step = steps[-1]
            if j == 0 and keep == 2:
                steps.append(shifted.steps[1])
                continue
            steps.append(Footstep(float(positions[j, 0]), float(positions[j, 1]), theta1, feet[j],
                                  prev_step.t_end_s, gait.step_duration_s))
        return FootstepPlan(tuple(steps), shifted.previous)

    def _circles(self) -> np.ndarray:
        """(k, 3) array of obstacle centre and inflated radius."""
        return planner_circles(self.obstacles, self.params.limits.obstacle_margin_m)

    def _warm_start(self, shifted: FootstepPlan, nominal: np.ndarray, circles: np.ndarray) -> np.ndarray:
        """Previous plan's future steps (it is ``current`` shifted), its tail from ``nominal``; points inside
        a circle pushed out radially."""
        n = self.gait.planned_steps
        guess = nominal.copy()
        prev = [s.position for s in shifted.steps[1:]][:n]
        guess[:len(prev)] = prev
        for j in range(n):
            for cx, cy, rho in circles:
                d = guess[j] - (cx, cy)
                dist = math.hypot(d[0], d[1])
                if dist < rho:
                    direction = d / dist if dist > 1e-6 else np.array([0.0, 1.0])
                    guess[j] = np.array([cx, cy]) + direction * (rho + 1e-3)
        return guess

    def _solve_nlp(self, s0: Footstep, rots: list[np.ndarray], targets: np.ndarray, circles: np.ndarray,
                   guess: np.ndarray, keep: int, shifted: FootstepPlan) -> tuple[np.ndarray, str] | None:
        n, slots = self.gait.planned_steps, self.params.obstacle_slots
        order = np.argsort(np.hypot(circles[:, 0] - s0.x, circles[:, 1] - s0.y) - circles[:, 2])[:slots]
        used = circles[order]
        obs = np.tile([s0.x + _FAR_M, s0.y, 0.0], (slots, 1))
        obs[:len(used)] = used
        p = np.concatenate([s0.position, [rots[0][0, 0], rots[0][1, 0], rots[1][0, 0], rots[1][1, 0]],
                            targets.ravel(), obs.ravel()])
        half = 0.5 * np.asarray(self.params.limits.step_region_m)
        lateral = np.array([[0.0, (1.0 if j % 2 == 0 else -1.0) * s0.foot.other.lateral_sign * self.gait.step_width_m]
                            for j in range(n)])
        lbg = np.concatenate([(lateral - half).ravel(), np.zeros(n * slots)])
        ubg = np.concatenate([(lateral + half).ravel(), np.full(n * slots, np.inf)])
        lbx = np.full(2 * n, -np.inf)
        ubx = np.full(2 * n, np.inf)
        if keep == 2:
            lbx[:2] = ubx[:2] = shifted.steps[1].position
            guess[0] = shifted.steps[1].position
        key = tuple(int(i) for i in order)
        lam_g, lam_x = np.zeros(lbg.size), np.zeros(lbx.size)
        if self._warm is not None and self._warm[1] == key:
            shift = int(round((s0.t_start_s - self._warm[0]) / self.gait.step_duration_s))
            if 0 <= shift < n:
                kin_prev, circ_prev = self._warm[2][:2 * n].reshape(n, 2), self._warm[2][2 * n:].reshape(n, slots)
                kin, circ = np.zeros((n, 2)), np.zeros((n, slots))
                kin[:n - shift], circ[:n - shift] = kin_prev[shift:], circ_prev[shift:]
                lam_g = np.concatenate([kin.ravel(), circ.ravel()])
                lam_x[:2 * (n - shift)] = self._warm[3][2 * shift:]
        sol = self._nlp.solver(x0=guess.ravel(), p=p, lbg=lbg, ubg=ubg, lbx=lbx, ubx=ubx, lam_g0=lam_g, lam_x0=lam_x)
        stats = self._nlp.solver.stats()
        if stats.get('success', False):
            self._warm = (s0.t_start_s, key, np.asarray(sol['lam_g'], dtype=float).ravel(),
                          np.asarray(sol['lam_x'], dtype=float).ravel())
        else:
            self._warm = None
        status = str(stats.get('return_status', 'unknown'))
        x = np.asarray(sol['x'], dtype=float).reshape(n, 2)
        g = np.asarray(sol['g'], dtype=float).ravel()
        tol = 1e-4
        feasible = bool(np.all(g >= lbg - tol) and np.all(g <= ubg + tol)) and not _violates(x, circles, tol)
        if not feasible or not np.all(np.isfinite(x)):
            self.last_status = f'nlp infeasible ({status})'
            return None
        return x, f'nlp ({status})'


def _violates(positions: np.ndarray, circles: np.ndarray, tol: float) -> bool:
    """Whether any footstep centre lies inside any inflated circle (by more than ``tol``)."""
    if circles.size == 0:
        return False
    d = np.hypot(positions[:, None, 0] - circles[None, :, 0], positions[:, None, 1] - circles[None, :, 1])
    return bool(np.any(d < circles[None, :, 2] - tol))


def extend_in_place(plan: FootstepPlan, planned_steps: int) -> FootstepPlan:
    """Pad a plan to ``planned_steps + 1`` steps by stepping in place (alternate feet at their last spots: the
    plan's own, else the previous support's)."""
    steps = list(plan.steps)
    last: dict[Foot, Footstep] = {plan.previous.foot: plan.previous}
    last.update({s.foot: s for s in steps})
    while len(steps) < planned_steps + 1:
        prev = steps[-1]
        foot = prev.foot.other
        ref = last.get(foot)
        if ref is None:     # only one foot known: place the other at the nominal side
            ref = prev
        step = Footstep(ref.x, ref.y, ref.theta, foot, prev.t_end_s, prev.duration_s)
        steps.append(step)
        last[foot] = step
    return FootstepPlan(tuple(steps), plan.previous)
