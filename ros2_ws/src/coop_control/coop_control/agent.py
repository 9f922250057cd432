"""One control tick of a walking humanoid: sensors in, joint command out (no ROS).

Pipeline per tick (paper Sect. V): footstep plan (a planner object, duck-typed
``.plan(t_s, current_plan, *planner_args) -> FootstepPlan``) -> IS-MPC (CoM/ZMP reference) ->
swing-foot trajectory -> whole-body QP. The MPC is fed its own reference state (CoM, CoM velocity,
ZMP) as in the paper ("the resulting CoM position and velocity are used as references"); the WBC
closes the loop on the measured state.

Modes: *standing* (no plan; CoM held above where it was, both feet in contact) and *walking*
(after :meth:`Agent.start_walking`). Every landed footstep is recorded with its plan
(:attr:`Agent.landings`) for metrics.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Any

import numpy as np
import pinocchio as pin

from coop_control.constants import GRAVITY_MPS2
from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, gait_phase
from coop_control.params import ParameterError, Params, require_positive
from coop_control.robot_model import RobotModel
from coop_control.rotations import mean_yaw, rotation_z, yaw_of_matrix
from coop_control.wbc import JointCommand, WbcParams, WbcTargets, WholeBodyController

MPC_STATES = ('reference', 'measured', 'blend', 'observer')


@dataclasses.dataclass(frozen=True)
class AgentParams(Params):
    """Agent-level settings."""

    control_period_s: float = 0.01
    vertical_hand_force_n: float = 0.0     # nominal f_z of the object on the hands (negative: hanging load)
    hands_follow_body: bool = True         # default hand targets: standing offset carried with the CoM/yaw ref
    com_generator: str = 'auto'            # 'ismpc', 'dcm' (ZMP on the moving-box centre), 'auto' (dcm if MPC fails)
    dcm_preview_s: float = 2.5
    # what the MPC starts from each tick: 'reference' (its own previous output, open loop), 'measured' (the
    # measured CoM position and velocity), 'blend' (the reference moved by mpc_feedback_gain towards the measured
    # state each tick) or 'observer' (the disturbance observer's CoM estimate from the measured CoM, and w_hat in
    # the stability constraint) [13]. In the closed-loop modes the WBC is given the MPC state at t_k (not its
    # prediction at t_k + delta) with the LIP acceleration of the ZMP planned over [t_k, t_k + delta], and its CoM
    # task weight is raised to closed_loop_com_weight: at the default w_com = 100 the QP realises only ~7 % of the
    # commanded CoM acceleration while walking (the LIP model the MPC relies on then does not hold).
    mpc_state: str = 'reference'
    # the known object load (hand_forces_world) enters the MPC as the disturbance it causes (eq. 1), so the CoM
    # plans to lean against it; without it the whole-body QP has to find that offset within the soles alone
    load_feedforward: bool = True
    posture_from_start: bool = True        # posture task reference: the joint angles of the first tick
    load_feedforward_ramp_s: float = 0.5   # standing from t = 0: the CoM leans back against the load this gradually
    mpc_feedback_gain: float = 0.2          # 'blend': fraction of (measured - reference) CoM state per tick
    closed_loop_com_weight: float = 1000.0  # WbcParams.w_com in the closed-loop modes (0: leave it)
    # centre the IS-MPC ZMP box (MpcParams.zmp_offset_x_m) in the CoP range of each sole where the ankle pitch
    # torque of the robot's weight plus the nominal load stays within its limit: 2 mm towards the heel unloaded,
    # 12 mm with 7.5 kg on the hands (the G1's ankle axis is 3.5 cm behind the sole centre, 35 N m)
    ankle_centred_zmp: bool = True

    def validate(self) -> None:
        require_positive(self, 'control_period_s', 'dcm_preview_s')
        if self.com_generator not in ('ismpc', 'dcm', 'auto'):
            raise ParameterError('com_generator', f"must be 'ismpc', 'dcm' or 'auto', got {self.com_generator!r}")
        if self.mpc_state not in MPC_STATES:
            raise ParameterError('mpc_state', f'must be one of {MPC_STATES}, got {self.mpc_state!r}')
        if not 0.0 < self.mpc_feedback_gain <= 1.0:
            raise ParameterError('mpc_feedback_gain', f'must be in (0, 1], got {self.mpc_feedback_gain!r}')
        if self.closed_loop_com_weight < 0:
            raise ParameterError('closed_loop_com_weight', f'must not be negative, got {self.closed_loop_com_weight!r}')


class DcmGenerator:
    """Fallback CoM generator (used when IS-MPC reports a failure): DCM tracking on the moving box.

    The reference divergent component ``xi_ref = eta int_t^inf exp(-eta (tau - t)) z_mb(tau) d tau`` is the
    bounded LIP solution for a ZMP on the moving-box centre ``z_mb`` (the IS-MPC stability condition with a
    zero-size box). The ZMP ``z = z_mb + (1 + k / eta) (xi - xi_ref)``, clipped to the box, makes ``xi``
    converge to ``xi_ref``; the LIP is integrated exactly over one period with that constant ZMP.
    """

    def __init__(self, eta: float, timestep_s: float, preview_s: float, double_support_s: float,
                 half_box_m: tuple[float, float] = (0.035, 0.035), gain: float = 3.0):
        self.eta, self.dt, self.ds = eta, timestep_s, double_support_s
        self.n = int(round(preview_s / timestep_s))
        decay = math.exp(-eta * timestep_s)
        self.w = decay ** np.arange(self.n) * (1.0 - decay)
        self.w_tail = decay**self.n
        self.half_box = np.asarray(half_box_m)
        self.gain = gain

    def step(self, t_s: float, com_xy: np.ndarray, com_velocity_xy: np.ndarray,
             plan: FootstepPlan) -> tuple[np.ndarray, ...]:
        """(com, com velocity, com acceleration, zmp) at t + delta from the reference state at t."""
        from coop_control.ismpc import moving_box

        eta, dt = self.eta, self.dt
        z, yaws = moving_box(plan, t_s, self.n + 1, dt, self.ds)
        xi_ref = self.w @ (0.5 * (z[:-1] + z[1:])) + self.w_tail * z[-1]
        xi = com_xy + com_velocity_xy / eta
        zmp = z[0] + (1.0 + self.gain / eta) * (xi - xi_ref)
        R = np.array([[math.cos(yaws[0]), -math.sin(yaws[0])], [math.sin(yaws[0]), math.cos(yaws[0])]])
        zmp = z[0] + R @ np.clip(R.T @ (zmp - z[0]), -self.half_box, self.half_box)
        a = 0.5 * (xi - zmp)
        b = 0.5 * (com_xy - zmp - com_velocity_xy / eta)
        e_p, e_m = math.exp(eta * dt), math.exp(-eta * dt)
        com = zmp + a * e_p + b * e_m
        vel = eta * (a * e_p - b * e_m)
        return com, vel, eta**2 * (com - zmp), zmp


@dataclasses.dataclass
class SensorData:
    """What a real robot (or the sim) gives each tick (``coop_sim.world.RobotState`` extends it with ground truth)."""

    t_s: float
    joint_positions: np.ndarray             # RobotModel.joint_names order
    joint_velocities: np.ndarray
    base_position_m: np.ndarray
    base_quat_xyzw: np.ndarray
    base_linear_velocity_mps: np.ndarray    # world frame
    base_angular_velocity_rps: np.ndarray   # base frame
    wrist_force_n: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((2, 3)))
    wrist_torque_nm: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((2, 3)))


@dataclasses.dataclass
class Landing:
    """A footstep as planned when it became the support, and where the sole actually is."""

    planned: Footstep
    measured_xy: np.ndarray
    measured_yaw: float


@dataclasses.dataclass
class TickOutput:
    """The command and what produced it (for logging and metrics)."""

    command: JointCommand
    plan: FootstepPlan | None
    com_ref_m: np.ndarray
    com_m: np.ndarray
    zmp_ref_xy: np.ndarray
    contact: tuple[bool, bool]
    mpc_ms: float
    wbc_ms: float
    tick_ms: float
    mpc_ok: bool


def q_from_sensors(robot: RobotModel, s: Any) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio (q, v) from sensor fields (base twist: linear world, angular base frame)."""
    qb = np.asarray(s.base_quat_xyzw, dtype=float)
    R = pin.Quaternion(qb[3], qb[0], qb[1], qb[2]).toRotationMatrix()
    q = np.concatenate([s.base_position_m, qb, s.joint_positions])
    v = np.concatenate([R.T @ np.asarray(s.base_linear_velocity_mps), s.base_angular_velocity_rps,
                        s.joint_velocities])
    return q, v


class Agent:
    """Planner + IS-MPC + swing + WBC for one robot. ``planner`` may be None (standing only)."""

    def __init__(self, robot: RobotModel, gait: GaitParams | None = None, planner: Any = None,
                 params: AgentParams | None = None, wbc_params: WbcParams | None = None,
                 mpc_params: Any = None, observer_params: Any = None):
        from coop_control.ismpc import MpcParams
        from coop_control.observer import ObserverParams

        self.robot = robot
        self.p = params or AgentParams()
        self.gait = gait or GaitParams(step_width_m=robot.foot_separation_m)
        self.planner = planner
        self.wbc = WholeBodyController(robot, wbc_params or WbcParams(control_period_s=self.p.control_period_s))
        self._mpc_params = mpc_params or MpcParams(timestep_s=self.p.control_period_s)
        self._observer_params = observer_params or ObserverParams()
        self.set_vertical_hand_force(self.p.vertical_hand_force_n)
        self.generator_used = ''
        self.disturbance_xy = np.zeros(2)      # w_hat (m/s^2) of the last tick
        self._data = robot.model.createData()
        self._sole_ids = [robot.frame_id(f) for f in robot.sole_frames]
        self._hand_ids = [robot.frame_id(f) for f in robot.hand_frames]
        # standing geometry: hand and CoM offsets in the feet-midpoint frame
        d = self._data
        q0 = robot.q_standing
        pin.framesForwardKinematics(robot.model, d, q0)
        mid = 0.5 * (d.oMf[self._sole_ids[0]].translation + d.oMf[self._sole_ids[1]].translation)
        self._com_offset0 = pin.centerOfMass(robot.model, d, q0) - mid
        self._hand_offset0 = np.array([d.oMf[h].translation - mid for h in self._hand_ids])
        self._hand_offset0 -= self._com_offset0 * np.array([1.0, 1.0, 0.0])
        self.plan: FootstepPlan | None = None
        self.landings: list[Landing] = []
        self._stand_com: np.ndarray | None = None
        self._ground_z = 0.0
        self._mpc_state: np.ndarray | None = None     # (3, 2): com, com velocity, zmp (reference)
        self._swing_key: float | None = None
        self._swing_start: tuple[np.ndarray, float] | None = None
        self._landed_key: float | None = None
        self._feet_now: tuple[np.ndarray, np.ndarray] = (np.zeros((2, 3)), np.zeros(2))
        self._walking_com_weight: float | None = None     # w_com to restore when walking starts after a stop
        self._stop_com_weight: float | None = None        # w_com to stand with after the requested stop
        self._com_now: np.ndarray | None = None
        self._vcom_now: np.ndarray | None = None
        self._stop_requested = False
        self._last_tick_s: float | None = None
        self._posture_q: np.ndarray | None = None     # None: the robot's standing posture
        self.skipped_tick_resets = 0           # times the MPC restarted from the measured CoM after skipped ticks

    # ----------------------------------------------------------------- helpers
    def _measure(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        m, d = self.robot.model, self._data
        pin.forwardKinematics(m, d, q, v)
        pin.updateFramePlacements(m, d)
        com = pin.centerOfMass(m, d, q, v, False).copy()
        vcom = d.vcom[0].copy()
        pos = np.array([d.oMf[f].translation for f in self._sole_ids])
        yaw = np.array([yaw_of_matrix(d.oMf[f].rotation) for f in self._sole_ids])
        self._feet_now = (pos, yaw)
        self._com_now, self._vcom_now = com, vcom
        return com, vcom, pos, yaw

    def footsteps_now(self, t_s: float) -> tuple[Footstep, Footstep]:
        """Measured feet as footsteps (left, right)."""
        pos, yaw = self._feet_now
        return (Footstep(float(pos[0, 0]), float(pos[0, 1]), float(yaw[0]), Foot.LEFT, t_s, self.gait.step_duration_s),
                Footstep(float(pos[1, 0]), float(pos[1, 1]), float(yaw[1]), Foot.RIGHT, t_s,
                         self.gait.step_duration_s))

    def start_walking(self, t_s: float, first_support: Foot = Foot.RIGHT, lead_s: float = 0.6) -> None:
        """Switch to walking: an initial plan (steps in place) from the measured feet whose first support
        starts ``lead_s`` later, so the CoM can start moving with the ZMP still between the feet."""
        from coop_control.leader_planner import initial_plan

        left, right = self.footsteps_now(t_s)
        self.plan = initial_plan(left, right, t_s + lead_s, self.gait, first_support)
        # the MPC starts from where the CoM is (after a stop it need not be where it was told to stand)
        com = self._com_now if self._com_now is not None else np.zeros(3)
        vel = self._vcom_now if self._vcom_now is not None else np.zeros(3)
        self._mpc_state = np.stack([com[:2], vel[:2], com[:2]])
        self._stop_requested = False
        self.mpc.reset()
        if self._walking_com_weight is not None:          # back to the walking weight after a stop
            self.wbc.p = dataclasses.replace(self.wbc.p, w_com=self._walking_com_weight)
            self._walking_com_weight = None
        self.observer.reset()

    def load_disturbance(self, hand_forces_world: np.ndarray, yaw_rad: float) -> np.ndarray:
        """``w = (S n_xy + z_c f_xy) / (m z_c)`` of eq. (1) for known hand forces (the L-dot term left out):
        ``n = sum_i (p_i - p_c) x f_i`` with the hands at their standing offsets from the CoM, turned by ``yaw_rad``."""
        f = np.asarray(hand_forces_world, dtype=float).reshape(2, 3)
        z_c = self.robot.com_height_m
        R = rotation_z(yaw_rad)
        r = self._hand_offset0 - np.array([0.0, 0.0, z_c])         # from the CoM (at z_c above the ground)
        n = sum(np.cross(R @ r[k], f[k]) for k in range(2))
        s_n = np.array([n[1], -n[0]])                   # S: rotation by -pi/2
        return (s_n + z_c * f[:, :2].sum(axis=0)) / (self.robot.mass_kg * z_c)

    def set_mpc_params(self, params: Any) -> None:
        """New IS-MPC parameters (MpcParams); the MPC is rebuilt (kept across :meth:`set_vertical_hand_force`)."""
        self._mpc_params = params
        self.set_vertical_hand_force(self.p.vertical_hand_force_n)

    def set_vertical_hand_force(self, force_z_n: float) -> None:
        """The nominal vertical force of a carried object on both hands (negative: hanging), f_bar_z of eq. (2):
        it sets eta (``eta^2 = (m g - f_z) / (m z_c)``), so the IS-MPC, the fallback generator and the observer
        are rebuilt (while standing: their state is reset at :meth:`start_walking`)."""
        from coop_control.ismpc import IsMpc
        from coop_control.lip import pendulum_frequency
        from coop_control.observer import DisturbanceObserver

        self.p = dataclasses.replace(self.p, vertical_hand_force_n=float(force_z_n))
        self.eta = pendulum_frequency(self.robot.mass_kg, self.robot.com_height_m, self.p.vertical_hand_force_n)
        mpc_params = self._mpc_params
        if self.p.ankle_centred_zmp:
            mpc_params = dataclasses.replace(mpc_params, zmp_offset_x_m=self.ankle_zmp_offset_m(force_z_n))
        self.mpc = IsMpc(mpc_params, self.gait, self.eta)
        mp = self.mpc.params
        self.dcm = DcmGenerator(self.eta, self.p.control_period_s, self.p.dcm_preview_s, self.gait.double_support_s,
                                (0.5 * mp.zmp_box_x_m, 0.5 * mp.zmp_box_y_m))
        self.observer = DisturbanceObserver(self._observer_params, self.eta, self.p.control_period_s)

    def ankle_zmp_offset_m(self, force_z_n: float) -> float:
        """Middle of the CoP range along a sole (from its centre, + ahead) that both the WBC's CoP box and the ankle
        pitch limit allow when the sole carries the robot's weight plus ``-force_z_n`` (single support, static):
        ``|f_z (x - x_ankle)| <= tau_max``. 0 for a robot without an ``ankle_pitch`` joint."""
        robot = self.robot
        limits = [robot.effort_limit_nm[i] for i, n in enumerate(robot.joint_names) if 'ankle_pitch' in n]
        if not limits:
            return 0.0
        weight_n = robot.mass_kg * GRAVITY_MPS2 - float(force_z_n)
        half_m = self.wbc.p.cop_margin * 0.5 * robot.foot_box_size_m[0]
        ankle_x_m = -float(robot.sole_from_ankle_m[0])         # the ankle axis in the sole frame
        reach_m = float(min(limits)) / max(weight_n, 1e-6)
        lo, hi = max(-half_m, ankle_x_m - reach_m), min(half_m, ankle_x_m + reach_m)
        return 0.5 * (lo + hi) if lo < hi else ankle_x_m

    def stop_walking(self, com_weight: float | None = None) -> None:
        """Stop at the next double support (the step in the air lands as planned) and stand there.

        ``com_weight``: the WBC's CoM task weight while standing, until walking starts again (None: unchanged).
        A stop in the middle of a disturbance lands with the lateral sway still moving the CoM; at the walking
        weight the QP realises only a small part of the CoM acceleration its PD asks for, and the CoM can drift
        over one foot.
        """
        if self.plan is not None:
            self._stop_requested = True
            self._stop_com_weight = com_weight

    @property
    def walking(self) -> bool:
        return self.plan is not None

    def _stop_if_requested(self, t_s: float) -> None:
        if not self._stop_requested or self.plan is None:
            return
        if gait_phase(self.plan, t_s, self.gait.double_support_s).double_support:
            # stand centred over the feet where they are, as in the standing posture
            pos, yaw = self._feet_now
            mid = 0.5 * (pos[0, :2] + pos[1, :2])
            offset = rotation_z(mean_yaw(float(yaw[0]), float(yaw[1])))[:2, :2] @ self._com_offset0[:2]
            self._stand_com = np.array([mid[0] + offset[0], mid[1] + offset[1], self._stand_com[2]])
            self.plan = None
            self._stop_requested = False
            if self._stop_com_weight is not None and self._walking_com_weight is None:
                self._walking_com_weight = self.wbc.p.w_com
                self.wbc.p = dataclasses.replace(self.wbc.p, w_com=self._stop_com_weight)
            self._swing_key = None

    # ----------------------------------------------------------------- tick
    def tick(self, sensors: Any, planner_args: tuple = (), hand_targets_world: np.ndarray | None = None,
             hand_velocities_world: np.ndarray | None = None,
             hand_forces_world: np.ndarray | None = None) -> TickOutput:
        """One control period. ``sensors`` has the :class:`SensorData` fields; ``hand_forces_world`` (2, 3),
        the measured force of a carried object on each hand, enters the WBC dynamics as a known load."""
        t0 = time.perf_counter()
        t = float(sensors.t_s)
        last_tick_s, self._last_tick_s = self._last_tick_s, t
        q, v = q_from_sensors(self.robot, sensors)
        com, vcom, feet_pos, feet_yaw = self._measure(q, v)
        gait = self.gait
        if self._stand_com is None:
            self._ground_z = float(feet_pos[:, 2].mean())
            self._stand_com = com.copy()
            if self.p.posture_from_start:        # the posture task holds the arms as they took the grasp
                self._posture_q = q.copy()
        self._stop_if_requested(t)
        z_com = self._ground_z + self.robot.com_height_m
        mpc_ms, mpc_ok = 0.0, True
        contact = (True, True)
        foot_p = feet_pos.copy()
        foot_R = np.array([rotation_z(y) for y in feet_yaw])
        foot_v = np.zeros((2, 6))
        foot_a = np.zeros((2, 6))
        if self.plan is None:
            yaw_ref = mean_yaw(float(feet_yaw[0]), float(feet_yaw[1]))
            zmp = self._stand_com[:2].copy()
            lean = np.zeros(2)
            if self.p.load_feedforward and hand_forces_world is not None:
                # static balance with the load: 0 = eta^2 (c - z) + w, so the CoM stands w / eta^2 behind the ZMP;
                # reached gradually from the start, so walking begins from the leaning posture
                ramp = min(1.0, t / self.p.load_feedforward_ramp_s)
                lean = -ramp * self.load_disturbance(hand_forces_world, yaw_ref) / self.eta**2
            com_ref = np.array([zmp[0] + lean[0], zmp[1] + lean[1], z_com])
            com_vel, com_acc = np.zeros(3), np.zeros(3)
        else:
            if self.planner is not None:
                self.plan = self.planner.plan(t, self.plan, *planner_args)
            from coop_control.leader_planner import shift_plan

            self.plan = shift_plan(self.plan, t)
            plan = self.plan
            from coop_control.ismpc import MpcState

            st = self._mpc_state.copy()
            if last_tick_s is not None and t - last_tick_s > 1.5 * self.p.control_period_s:
                # ticks were skipped (real-time mode, a slow host): the reference state lost its timeline,
                # so the MPC starts again from the measured CoM (as at the start of walking)
                st[0], st[1] = com[:2], vcom[:2]
                self.skipped_tick_resets += 1
            w_hat = None
            closed_loop = self.p.mpc_state != 'reference'
            if closed_loop and self.p.closed_loop_com_weight > 0 and self.wbc.p.w_com != self.p.closed_loop_com_weight:
                self.wbc.p = dataclasses.replace(self.wbc.p, w_com=self.p.closed_loop_com_weight)
            if self.p.mpc_state == 'measured':
                st[0], st[1] = com[:2], vcom[:2]
            elif self.p.mpc_state == 'blend':
                g = self.p.mpc_feedback_gain
                st[0] += g * (com[:2] - st[0])
                st[1] += g * (vcom[:2] - st[1])
            elif self.p.mpc_state == 'observer':
                # the ZMP the WBC was asked for drives the observer: w_hat also absorbs ZMP tracking errors
                w_hat = self.observer.update(com[:2], vcom[:2], st[2])
                est = self.observer.state
                st[0], st[1] = est[0], est[1]
                self.disturbance_xy = w_hat
            elif self.p.load_feedforward and hand_forces_world is not None:
                # the known part of w (eq. 1): the moment and horizontal push of the nominal object load, with
                # the hands where the standing posture holds them (not where the admittance moved them)
                w_hat = self.load_disturbance(hand_forces_world, plan.steps[0].theta)
                self.disturbance_xy = w_hat
            tm = time.perf_counter()
            res = None
            if self.p.com_generator != 'dcm':
                res = self.mpc.step(t, MpcState(st[0].copy(), st[1].copy(), st[2].copy()), plan, w_hat)
                mpc_ok = res.ok
            if res is not None and (res.ok or self.p.com_generator == 'ismpc'):
                c, cv, ca, zmp = res.com, res.com_velocity, res.com_acceleration, res.zmp.copy()
                self.generator_used = 'ismpc'
            else:
                c, cv, ca, zmp = self.dcm.step(t, st[0], st[1], plan)
                self.generator_used = 'dcm'
            mpc_ms = (time.perf_counter() - tm) * 1e3
            self._mpc_state = np.stack([c, cv, zmp])
            if not closed_loop:
                # open loop: the prediction at t_k + delta (the reference the WBC PD tracks, as before)
                com_ref = np.array([c[0], c[1], z_com])
                com_vel = np.array([cv[0], cv[1], 0.0])
                com_acc = np.array([ca[0], ca[1], 0.0])
            else:
                # closed loop: the state at t_k the MPC started from (the measured one: the PD adds nothing)
                # and the LIP acceleration of the mean ZMP of [t_k, t_k + delta]. The prediction at t_k + delta
                # compared with the state at t_k gave the PD a positive CoM velocity feedback (kp delta v).
                a2 = self.eta**2 * (st[0] - 0.5 * (st[2] + zmp)) + (np.zeros(2) if w_hat is None else w_hat)
                com_ref = np.array([st[0][0], st[0][1], z_com])
                com_vel = np.array([st[1][0], st[1][1], 0.0])
                com_acc = np.array([a2[0], a2[1], 0.0])
            ph = gait_phase(plan, t, gait.double_support_s)
            sup = plan.steps[0]
            nxt = plan.steps[1] if len(plan.steps) > 1 else sup
            yaw_ref = mean_yaw(sup.theta, nxt.theta)
            if ph.double_support:
                self._swing_key = None
            else:
                k_sw = int(sup.foot.other)
                if self._landed_key != sup.t_start_s:       # the support foot has settled: record it
                    self._landed_key = sup.t_start_s
                    k_sup = int(sup.foot)
                    self.landings.append(Landing(sup, feet_pos[k_sup, :2].copy(), float(feet_yaw[k_sup])))
                if self._swing_key != sup.t_start_s:
                    self._swing_key = sup.t_start_s
                    self._swing_start = (feet_pos[k_sw].copy(), float(feet_yaw[k_sw]))
                if nxt is not sup:
                    from coop_control.swing import swing_pose

                    start, start_yaw = self._swing_start
                    end = np.array([nxt.x, nxt.y, self._ground_z])
                    ss = sup.duration_s - gait.double_support_s
                    p3, v3, a3, yw = swing_pose(start, start_yaw, end, nxt.theta, ph.phase, ss, gait.swing_height_m)
                    contact = (k_sw != 0, k_sw != 1)
                    foot_p[k_sw] = p3
                    foot_R[k_sw] = rotation_z(float(yw[0]))
                    foot_v[k_sw] = np.concatenate([v3, [0.0, 0.0, yw[1]]])
                    foot_a[k_sw] = np.concatenate([a3, [0.0, 0.0, yw[2]]])
        R_yaw = rotation_z(yaw_ref)
        if hand_targets_world is None and self.p.hands_follow_body:
            hand_targets_world = com_ref * np.array([1.0, 1.0, 0.0]) + self._hand_offset0 @ R_yaw.T
            hand_velocities_world = np.tile(com_vel * np.array([1.0, 1.0, 0.0]), (2, 1))
        targets = WbcTargets(
            com_position_m=com_ref, com_velocity_mps=com_vel, com_acceleration_mps2=com_acc, contact=contact,
            foot_position_m=foot_p, foot_rotation=foot_R, foot_velocity=foot_v, foot_acceleration=foot_a,
            torso_rotation=R_yaw, hand_position_m=hand_targets_world, hand_velocity_mps=hand_velocities_world,
            hand_forces_world_n=hand_forces_world, posture_q=self._posture_q,
        )
        cmd = self.wbc.solve(q, v, targets)
        return TickOutput(command=cmd, plan=self.plan, com_ref_m=com_ref, com_m=com, zmp_ref_xy=zmp,
                          contact=contact, mpc_ms=mpc_ms, wbc_ms=cmd.total_ms,
                          tick_ms=(time.perf_counter() - t0) * 1e3, mpc_ok=mpc_ok)

