"""Whole-body QP controller on Pinocchio dynamics, solved with ProxSuite (dense, warm-started).

Decision variables ``x = (qdd (nv), w_left (6), w_right (6))``: joint accelerations and the contact
wrenches of both soles, each expressed in its sole frame (force, then torque). The joint torques
are eliminated with the equations of motion ``M qdd + h = S^T tau + J_c^T w`` and recovered after
the solve. The problem has a fixed size (one ProxSuite object built once, matrices updated each
tick): a foot not in contact has its wrench forced to zero instead of its acceleration.

Equalities (18): floating-base rows of the dynamics (6); per foot, stance: sole spatial
acceleration = 0 (plus a small velocity damping); swing: wrench = 0.
Inequalities (nv - 6 + 22): torque limits; per foot, fz >= 0, linearised friction pyramid
|fx|, |fy| <= mu fz, CoP inside the sole box shrunk by ``cop_margin`` (|tx| <= w/2 fz,
|ty| <= l/2 fz), |tz| <= mu_yaw fz.
Weighted tasks (least squares on accelerations, PD + feed-forward; one object each in
:mod:`coop_control.wbc_tasks`), assembled in this order: CoM (from IS-MPC), centroidal angular momentum
damping, swing-foot pose, torso and pelvis orientation, both hand positions (world frame, position error
saturated so an unreachable target cannot pull the CoM), joint posture; then a small regularisation of
qdd and wrenches. The paper (Sect. V) sends the CoM reference from IS-MPC and the hand references from the
admittance to this controller. The servo references are taken at mid-period of
:data:`coop_control.constants.CONTROL_PERIOD_S`.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pinocchio as pin
import proxsuite

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.params import Params, require_non_negative, require_positive
from coop_control.robot_model import RobotModel
from coop_control.wbc_tasks import (
    AngularMomentumTask,
    ComTask,
    HandPositionTask,
    OrientationTask,
    PostureTask,
    SwingFootTask,
    Task,
    WbcState,
)


@dataclasses.dataclass(frozen=True)
class WbcParams(Params):
    """Task weights and gains (PD gains in 1/s^2 and 1/s), contact model, servo gains, solver settings.

    The default weights (CoM 100, hands 10, centroidal angular momentum damping 10 with kd 10, torso and pelvis 10,
    posture 0.5) let the angular momentum damping and the posture take part of the CoM acceleration IS-MPC plans
    (``scripts/walk.sh --pattern all``: realised vs commanded slope about 0.55 forward, 0.67 lateral).
    These are the weights of the open loop (``AgentParams.mpc_state = 'reference'``), which integrates its own plan
    and does not need the LIP to hold. :meth:`lip_tracking` is the set under which the QP realises the plan (the
    LIP then holds) and the one the closed-loop MPC states take (``coop_control.agent.wbc_params_for``).

    ``yaw_friction_mu`` bounds the yaw torque of each sole, ``|tz| <= yaw_friction_mu fz`` (m): the simulator's
    box feet resist yaw only through friction at their contact points, and without this row the QP is free to
    ask for internal yaw torques between the feet in double support that spin them. 0 drops the row.
    """

    w_com: float = 100.0
    kp_com: float = 100.0
    kd_com: float = 20.0
    w_foot: float = 100.0
    kp_foot: float = 400.0
    kd_foot: float = 40.0
    w_torso: float = 10.0
    w_pelvis: float = 10.0
    kp_orientation: float = 100.0
    kd_orientation: float = 20.0
    w_hand: float = 10.0
    kp_hand: float = 100.0
    kd_hand: float = 20.0
    hand_error_clip_m: float = 0.05
    w_angular_momentum: float = 10.0
    kd_angular_momentum: float = 10.0
    w_posture: float = 0.5
    kp_posture: float = 50.0
    kd_posture: float = 14.0
    w_qdd_reg: float = 1e-4
    w_wrench_reg: float = 1e-5
    contact_damping: float = 10.0
    friction_mu: float = 0.6
    yaw_friction_mu: float = 0.02   # |tz| <= yaw_friction_mu fz per sole (m); 0: no row
    cop_margin: float = 0.85        # fraction of the half sole size the CoP may use
    min_normal_force_n: float = 5.0
    servo_kp_nm_per_rad: float = 40.0
    servo_kd_nms_per_rad: float = 2.0
    eps_abs: float = 1e-5
    eps_primal_inf: float = 1e-2
    max_iter: int = 200

    @classmethod
    def lip_tracking(cls, **overrides) -> WbcParams:
        """Weights under which the QP realises the CoM acceleration IS-MPC plans and the contact ZMP stays on the
        planned one: the CoM task (3000) outweighs the centroidal angular momentum damping (100, with a low gain,
        kd 2, so that it does not brake the body's rotation after a push), the swing foot (300), the hands (20),
        torso and pelvis (10) and the posture (0.5); the damping cancels the swing leg's angular momentum rate,
        which otherwise moves the contact ZMP by 2-3 cm. ``scripts/walk.sh --pattern all --mpc-state observer``:
        slope 0.95 / 0.99 (x / y), R^2 0.87 / 0.98, planned vs contact ZMP 1.37 cm RMS, footsteps within 5.3 mm of
        plan (the swing foot at 100: 0.97 / 0.99, 0.90 / 0.98, 1.55 cm, 12 mm). The hands' weight is
        twice the open loop's: at 10 the object trailed the path in the turns (s2 in process: path RMSE 0.123 m at
        10, 0.118 at 20, 0.119 at 30; the follower up to 0.10 m from where the open loop's walks) and 6 kg put on
        the table made both guards let go (``coop_sim.tv_lip_compare`` mass_up: carried on at 20); at 30 the
        two-robot Monte Carlo lost 2 of 20 runs (seed 0), at 100 (with the foot at 300) 7 of 20, the followers
        falling 2.7-4.7 s into heavy-table runs, though three carriers (``n3_long_table``) follow the 90-degree
        turn only with stiff hands (in process, path RMSE 0.20-0.22 m at 20, 0.202 at 40, 0.116 at 100, the
        swing foot at 100; the open loop 0.118); at 20 it carries 60 / 60 (seeds 0, 1, 2)."""
        return cls(**{'w_com': 3000.0, 'w_angular_momentum': 100.0, 'kd_angular_momentum': 2.0, 'w_hand': 20.0,
                      'w_foot': 300.0, **overrides})

    @classmethod
    def overrides_from_dict(cls, data, prefix: str = 'wbc') -> dict:
        """Some fields from a mapping, checked as :meth:`from_dict` checks them (an unknown key, a wrong type or a value
        out of range names ``prefix.key``): what an agent's own file sets over the weights its MPC state takes
        (:func:`coop_control.agent.wbc_params_for`)."""
        parsed = cls.from_dict(data, prefix=prefix)
        return {key: getattr(parsed, key) for key in (data or {})}

    def validate(self) -> None:
        require_positive(self, 'friction_mu', 'eps_abs', 'max_iter')
        require_non_negative(self, 'w_com', 'w_foot', 'w_torso', 'w_pelvis', 'w_hand', 'w_posture',
                             'servo_kp_nm_per_rad', 'servo_kd_nms_per_rad', 'min_normal_force_n')


@dataclasses.dataclass
class WbcTargets:
    """References for one tick (world frame). Feet: used for a foot not in contact (swing)."""

    com_position_m: np.ndarray
    com_velocity_mps: np.ndarray
    com_acceleration_mps2: np.ndarray
    contact: tuple[bool, bool]                 # (left, right) in contact
    foot_position_m: np.ndarray                # (2, 3)
    foot_rotation: np.ndarray                  # (2, 3, 3)
    foot_velocity: np.ndarray                  # (2, 6) linear, angular
    foot_acceleration: np.ndarray              # (2, 6)
    torso_rotation: np.ndarray                 # (3, 3); the pelvis task uses the same reference
    hand_position_m: np.ndarray | None = None  # (2, 3); None: hands follow the posture task only
    hand_velocity_mps: np.ndarray | None = None
    posture_q: np.ndarray | None = None        # (nq,); None: the standing posture
    hand_forces_world_n: np.ndarray | None = None  # (2, 3) measured force of the object on each hand


@dataclasses.dataclass
class ServoCommand:
    """Per-joint servo command (SI): ``tau = effort + kp (position - q) + kd (velocity - qd)``, names in order."""

    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray
    kp: np.ndarray
    kd: np.ndarray


@dataclasses.dataclass
class JointCommand(ServoCommand):
    """The whole-body QP's servo command (names in RobotModel.joint_names order) plus its diagnostics."""

    qdd: np.ndarray               # (nv,) QP joint accelerations
    wrenches: np.ndarray          # (2, 6) sole wrenches (sole frame)
    ok: bool
    total_ms: float


class WholeBodyController:
    """Builds the QP once; :meth:`solve` updates it from the state and the targets and returns a command.

    Setting :attr:`p` rebuilds the tasks from its weights and gains (taken from the next solve on); the contact
    model and the solver settings stay those the controller was built with.
    """

    N_FEET = 2
    N_CONE = 11     # wrench inequality rows per foot

    def __init__(self, robot: RobotModel, params: WbcParams | None = None):
        self.robot = robot
        self._p = params or WbcParams()
        m = robot.model
        self.model, self.data = m, m.createData()
        self.nv = nv = m.nv
        self.nj = nv - 6
        self.n = n = nv + 6 * self.N_FEET
        self.n_eq = 6 + 6 * self.N_FEET
        self.n_in = self.nj + self.N_CONE * self.N_FEET
        self.sole_ids = [robot.frame_id(f) for f in robot.sole_frames]
        self.hand_ids = [robot.frame_id(f) for f in robot.hand_frames]
        self._zero_nv = np.zeros(robot.nv)
        self.torso_id = robot.frame_id(robot.torso_frame)
        self.pelvis_id = next(i for i, f in enumerate(m.frames) if f.parentJoint == 1 and f.type == pin.BODY)
        self.tau_max = robot.effort_limit_nm.copy()
        self.tasks: tuple[Task, ...] = ()
        self._build_tasks()
        self.H = np.zeros((n, n))
        self.g = np.zeros(n)
        self.A = np.zeros((self.n_eq, n))
        self.b = np.zeros(self.n_eq)
        self.C = np.zeros((self.n_in, n))
        self.l = np.zeros(self.n_in)
        self.u = np.zeros(self.n_in)
        self._build_contact_rows()
        self.qp = proxsuite.proxqp.dense.QP(n, self.n_eq, self.n_in)
        s = self.qp.settings
        s.eps_abs, s.eps_rel, s.max_iter = self.p.eps_abs, 0.0, self.p.max_iter
        s.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        s.verbose = False
        s.eps_primal_inf = self.p.eps_primal_inf
        self._initialised = False
        self._a0 = np.zeros(nv)
        self.last_wrenches = np.zeros((2, 6))
        self.retries = 0
        self.failures = 0

    @property
    def p(self) -> WbcParams:
        return self._p

    @p.setter
    def p(self, params: WbcParams) -> None:
        self._p = params
        self._build_tasks()

    def _build_tasks(self) -> None:
        """The weighted tasks from :attr:`p`, in the order the cost is assembled."""
        p, robot = self._p, self.robot
        self.tasks = (
            ComTask(p.w_com, p.kp_com, p.kd_com),
            AngularMomentumTask(p.w_angular_momentum, p.kd_angular_momentum),
            *(SwingFootTask(k, fid, p.w_foot, p.kp_foot, p.kd_foot) for k, fid in enumerate(self.sole_ids)),
            OrientationTask(self.torso_id, p.w_torso, p.kp_orientation, p.kd_orientation),
            OrientationTask(self.pelvis_id, p.w_pelvis, p.kp_orientation, p.kd_orientation),
            *(HandPositionTask(k, fid, p.w_hand, p.kp_hand, p.kd_hand, p.hand_error_clip_m)
              for k, fid in enumerate(self.hand_ids)),
            PostureTask(robot.q_standing, p.w_posture, p.kp_posture, p.kd_posture),
        )

    def _build_contact_rows(self) -> None:
        """The wrench rows of the inequalities are constant in the sole frame."""
        p, lx, ly = self.p, 0.5 * self.robot.foot_box_size_m[0], 0.5 * self.robot.foot_box_size_m[1]
        lx, ly = p.cop_margin * lx, p.cop_margin * ly
        mu, mz = p.friction_mu / np.sqrt(2.0), p.yaw_friction_mu
        # each row r . w within [lo, hi]
        rows = [
            ([0, 0, 1, 0, 0, 0], 0.0, np.inf),          # fz >= 0 (min force set per tick)
            ([1, 0, -mu, 0, 0, 0], -np.inf, 0.0),
            ([1, 0, mu, 0, 0, 0], 0.0, np.inf),
            ([0, 1, -mu, 0, 0, 0], -np.inf, 0.0),
            ([0, 1, mu, 0, 0, 0], 0.0, np.inf),
            ([0, 0, -ly, 1, 0, 0], -np.inf, 0.0),       # |tx| <= ly fz
            ([0, 0, ly, 1, 0, 0], 0.0, np.inf),
            ([0, 0, -lx, 0, 1, 0], -np.inf, 0.0),       # |ty| <= lx fz
            ([0, 0, lx, 0, 1, 0], 0.0, np.inf),
            ([0, 0, -mz, 0, 0, 1], -np.inf, 0.0),       # |tz| <= mu_yaw fz
            ([0, 0, mz, 0, 0, 1], 0.0, np.inf),
        ]
        if mz <= 0.0:         # row dropped: unbounded
            rows[-2] = ([0, 0, 0, 0, 0, 0], -np.inf, np.inf)
            rows[-1] = ([0, 0, 0, 0, 0, 0], -np.inf, np.inf)
        self._cone = np.array([r[0] for r in rows], dtype=float)
        self._cone_l = np.array([r[1] for r in rows])
        self._cone_u = np.array([r[2] for r in rows])
        nc = self.N_CONE
        for k in range(self.N_FEET):
            r0 = self.nj + nc * k
            c0 = self.nv + 6 * k
            self.C[r0:r0 + nc, c0:c0 + 6] = self._cone
            self.l[r0:r0 + nc] = self._cone_l
            self.u[r0:r0 + nc] = self._cone_u
        self.l[self.nj:][np.isinf(self.l[self.nj:])] = -1e20
        self.u[self.nj:][np.isinf(self.u[self.nj:])] = 1e20

    def _frame_jacobian(self, fid: int, ref: pin.ReferenceFrame) -> np.ndarray:
        return pin.getFrameJacobian(self.model, self.data, fid, ref)

    def solve(self, q: np.ndarray, v: np.ndarray, targets: WbcTargets) -> JointCommand:
        """One QP solve at state (q, v) (Pinocchio free flyer). Never raises on a failed solve."""
        t0 = time.perf_counter()
        state, M, h = self._kinematics(q, v)
        self.H[:] = 0.0
        self.g[:] = 0.0
        self.A[:] = 0.0
        tau_ext = self._external_torques(targets)
        Jc = self._dynamics_and_contacts(M, h, tau_ext, targets)
        self._torque_limits(M, h, Jc, tau_ext, targets)
        self._cost(state, targets)
        x, ok = self._solve_qp()
        return self._command(q, v, M, h, Jc, tau_ext, x, ok, t0)

    def _kinematics(self, q: np.ndarray, v: np.ndarray) -> tuple[WbcState, np.ndarray, np.ndarray]:
        """Pinocchio pass at (q, v): the mass matrix M, the nonlinear effects h, the CoM and centroidal terms, and the
        frame placements, velocities and drift accelerations (qdd = 0) that the tasks read."""
        m, d = self.model, self.data
        pin.computeAllTerms(m, d, q, v)          # M, nle, joint Jacobians, com, Jcom
        M, h = d.M, d.nle
        com, vcom, Jcom = d.com[0].copy(), d.vcom[0].copy(), d.Jcom.copy()
        pin.computeCentroidalMapTimeVariation(m, d, q, v)     # Ag, dAg
        Ag_ang, dAg_v = d.Ag[3:].copy(), d.dAg[3:] @ v
        L_ang = Ag_ang @ v
        pin.forwardKinematics(m, d, q, v, self._a0)     # drift accelerations (qdd = 0)
        pin.updateFramePlacements(m, d)
        pin.centerOfMass(m, d, pin.ACCELERATION, False)
        acom0 = d.acom[0].copy()
        return WbcState(m, d, q, v, com, vcom, Jcom, acom0, Ag_ang, dAg_v, L_ang), M, h

    def _external_torques(self, targets: WbcTargets) -> np.ndarray:
        """Generalised forces of the measured hand forces (known external forces), ``sum_k J_hand,k^T f_k``."""
        if targets.hand_forces_world_n is None:
            return self._zero_nv
        return sum(self._frame_jacobian(fid, pin.LOCAL_WORLD_ALIGNED)[:3].T @ targets.hand_forces_world_n[k]
                   for k, fid in enumerate(self.hand_ids))

    def _dynamics_and_contacts(self, M: np.ndarray, h: np.ndarray, tau_ext: np.ndarray,
                               targets: WbcTargets) -> list[np.ndarray]:
        """Equalities: the floating-base rows ``M_b qdd + h_b = J_c,b^T w + tau_ext,b``; per sole in contact,
        sole acceleration ``J qdd + Jdot v = -contact_damping * (sole velocity)``, per swinging sole, ``w = 0``.
        Returns the sole Jacobians (LOCAL)."""
        m, d, nv, A, b = self.model, self.data, self.nv, self.A, self.b
        LOCAL = pin.LOCAL
        A[:6, :nv] = M[:6]
        b[:6] = -h[:6] + tau_ext[:6]
        Jc = []
        for k, fid in enumerate(self.sole_ids):
            J = self._frame_jacobian(fid, LOCAL)
            Jc.append(J)
            c0 = nv + 6 * k
            A[:6, c0:c0 + 6] = -J[:, :6].T
            r0 = 6 + 6 * k
            if targets.contact[k]:
                drift = pin.getFrameAcceleration(m, d, fid, LOCAL).vector
                vel = pin.getFrameVelocity(m, d, fid, LOCAL).vector
                A[r0:r0 + 6, :nv] = J
                b[r0:r0 + 6] = -drift - self.p.contact_damping * vel
            else:
                A[r0:r0 + 6, c0:c0 + 6] = np.eye(6)
                b[r0:r0 + 6] = 0.0
        return Jc

    def _torque_limits(self, M: np.ndarray, h: np.ndarray, Jc: list[np.ndarray], tau_ext: np.ndarray,
                       targets: WbcTargets) -> None:
        """Inequalities that change per tick: ``|M_j qdd + h_j - J_c,j^T w - tau_ext,j| <= tau_max`` and the
        minimum normal force of a sole in contact (the cone rows are constant)."""
        nv, nj, C, l, u = self.nv, self.nj, self.C, self.l, self.u
        C[:nj, :nv] = M[6:]
        for k in range(self.N_FEET):
            C[:nj, nv + 6 * k:nv + 6 * k + 6] = -Jc[k][:, 6:].T
        l[:nj] = -self.tau_max - h[6:] + tau_ext[6:]
        u[:nj] = self.tau_max - h[6:] + tau_ext[6:]
        for k in range(self.N_FEET):
            l[nj + self.N_CONE * k] = self.p.min_normal_force_n if targets.contact[k] else 0.0

    def _cost(self, state: WbcState, targets: WbcTargets) -> None:
        """The tasks, then the regularisation of qdd and wrenches. The tasks in Jacobian form are stacked, rows
        ``sqrt(w_i) J_i`` and ``sqrt(w_i) a_i`` in task order, so that ``sum_i w_i J_i^T J_i`` is one product
        ``J_s^T J_s`` (and ``sum_i w_i J_i^T a_i`` one more); the posture task adds its own on the diagonal."""
        H, g, nv, p = self.H, self.g, self.nv, self.p
        rows, rhs = [], []
        for task in self.tasks:
            if isinstance(task, PostureTask):
                task.add_to_cost(H, g, state, targets)
                continue
            out = task.terms(state, targets)
            if out is None:
                continue
            J, a = out
            root_w = math.sqrt(task.weight)
            rows.append(root_w * J)
            rhs.append(root_w * a)
        if rows:
            J_s = np.concatenate(rows)
            H[:nv, :nv] += J_s.T @ J_s
            g[:nv] -= J_s.T @ np.concatenate(rhs)
        diag = np.einsum('ii->i', H)        # a view of H's diagonal
        diag[:nv] += p.w_qdd_reg
        diag[nv:] += p.w_wrench_reg

    def _solve_qp(self) -> tuple[np.ndarray, bool]:
        """ProxSuite solve, warm-started; on failure a cold retry, then one without torque limits (the torques are
        clipped afterwards); if still unsolved, zero acceleration with the last wrenches (gravity-compensating)."""
        H, g, A, b, C, l, u, nj = self.H, self.g, self.A, self.b, self.C, self.l, self.u, self.nj
        if not self._initialised:
            self.qp.init(H, g, A, b, C, l, u)
            self._initialised = True
        else:
            self.qp.update(H, g, A, b, C, l, u)
        self.qp.solve()
        solved = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        if self.qp.results.info.status != solved:
            # warm starts across a contact switch can trip ProxSuite's infeasibility test: retry cold
            self.qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.NO_INITIAL_GUESS
            self.qp.init(H, g, A, b, C, l, u)
            self.qp.solve()
            if self.qp.results.info.status != solved:
                l[:nj], u[:nj] = -1e20, 1e20
                self.qp.init(H, g, A, b, C, l, u)
                self.qp.solve()
            self.qp.settings.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            self.retries += 1
        x = self.qp.results.x
        ok = self.qp.results.info.status == solved and np.all(np.isfinite(x))
        if not ok:
            x = np.concatenate([np.zeros(self.nv), self.last_wrenches.ravel()])
            self._initialised = False
            self.failures += 1
        return x, bool(ok)

    def _command(self, q: np.ndarray, v: np.ndarray, M: np.ndarray, h: np.ndarray, Jc: list[np.ndarray],
                 tau_ext: np.ndarray, x: np.ndarray, ok: bool, t0: float) -> JointCommand:
        """Torques from the equations of motion (clipped to their limits) and servo references at mid-period, so
        that the PD term averages to zero along the planned motion."""
        p, nv, nj = self.p, self.nv, self.nj
        qdd = x[:nv].copy()
        w = x[nv:].reshape(2, 6).copy()
        self.last_wrenches = w
        tau = M[6:] @ qdd + h[6:] - Jc[0][:, 6:].T @ w[0] - Jc[1][:, 6:].T @ w[1] - tau_ext[6:]
        tau = np.clip(tau, -self.tau_max, self.tau_max)
        dt = CONTROL_PERIOD_S
        q_ref_j = q[7:] + 0.5 * dt * v[6:] + 0.125 * dt * dt * qdd[6:]
        v_ref_j = v[6:] + 0.5 * dt * qdd[6:]
        nj_ones = np.ones(nj)
        return JointCommand(
            names=self.robot.joint_names, position=q_ref_j, velocity=v_ref_j, effort=tau,
            kp=p.servo_kp_nm_per_rad * nj_ones, kd=p.servo_kd_nms_per_rad * nj_ones,
            qdd=qdd, wrenches=w, ok=ok, total_ms=(time.perf_counter() - t0) * 1e3,
        )
