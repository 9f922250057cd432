"""What both carriers of the paper (Fig. 2) run on top of :class:`coop_control.agent.Agent`. No ROS.

Every tick: gate the sensors, turn the wrist readings into the force the object applies on each hand
(world frame), low-pass filter it (3.18 Hz), run the hand admittance in the local frame F (Sect. IV),
plan footsteps, and hand the admittance positions to the agent's IS-MPC + whole-body QP. A role
supplies the footstep planner (:meth:`CarrierRole.plan_footsteps`): the leader's task
(:mod:`coop_control.leader_role`) or the follower's own hands (:mod:`coop_control.follower_role`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from coop_control.admittance import AdmittanceParams, HandAdmittance
from coop_control.agent import Agent, AgentParams, TickOutput
from coop_control.constants import CONTROL_PERIOD_S, GRAVITY_MPS2
from coop_control.filters import LowPassFilter
from coop_control.footstep import Foot, FootstepPlan, GaitParams
from coop_control.grasp_guard import GraspGuard, GraspGuardParams
from coop_control.local_frame import LocalFrame, local_frame
from coop_control.params import Params, require_non_negative, require_positive
from coop_control.robot_model import RobotModel
from coop_control.rotations import mean_yaw, yaw_of_matrix
from coop_control.sensors import InputGate, InputGateParams, SensorData, q_from_sensors

# what a tick reports of itself (the values of coop_msgs/GaitState's STATUS_* constants)
STATUS_OK, STATUS_FALLBACK, STATUS_HOLD, STATUS_LET_GO = 0, 1, 2, 3


@dataclasses.dataclass(frozen=True)
class RoleParams(Params):
    """Settings shared by both roles.

    ``weigh_object``: weigh the object while standing (the wrist forces over ``[weigh_from_s, settle_s]``) and use
    the measured share as f_bar (admittance rest force, WBC load, eta) instead of ``nominal_object_mass_kg``.
    """

    force_cutoff_hz: float = 3.18
    settle_s: float = 0.5                  # stand still this long, then walk
    walk: bool = True
    nominal_object_mass_kg: float = 10.0   # the paper's nominal f_z: half the object's weight on each robot
    max_consecutive_failures: int = 3      # this many solver failures in a row: stop stepping, hold in double support
    weigh_object: bool = True
    weigh_from_s: float = 0.25
    resume_after_s: float = 0.3            # stepping resumes once inputs and solvers are good again this long
    let_go_com_weight: float = 1000.0      # WBC CoM weight at least, standing after letting go (Agent.stop_walking)
    wbc_measured_load: bool = False        # lip_force 'measured': the WBC's known load is the measured one too

    def validate(self) -> None:
        require_positive(self, 'force_cutoff_hz')
        require_non_negative(self, 'settle_s')


@dataclasses.dataclass
class RoleOutput:
    """One tick of a role: the agent's output plus what the gait-state message reports."""

    tick: TickOutput
    delta_p_xy: np.ndarray
    delta_theta: float
    hand_error_xy: np.ndarray
    hand_forces_world: np.ndarray        # (2, 3) filtered, the object's force on each hand
    hand_positions_local: np.ndarray     # (2, 3) admittance r_i in F
    footstep_ms: float
    rejected_inputs: int
    stepping: bool
    support_foot: int                    # Foot value, or 2 in double support
    solver_failures: int = 0             # MPC or WBC failures so far (each fell back)
    holding: bool = False                # stepping stopped: stale input, repeated solver failures, let go
    open_hands: bool = False             # the hands let go of the object (an abnormal pull, GraspGuard)

    @property
    def status(self) -> int:
        """STATUS_LET_GO, STATUS_HOLD, STATUS_FALLBACK (a solver failed this tick) or STATUS_OK."""
        if self.open_hands:
            return STATUS_LET_GO
        if self.holding:
            return STATUS_HOLD
        return STATUS_OK if self.tick.mpc_ok else STATUS_FALLBACK


class CarrierRole:
    """Shared machinery: sensor gate, wrist force, filter, admittance in F, agent tick."""

    def __init__(self, robot: RobotModel, admittance: AdmittanceParams, params: RoleParams | None = None,
                 gait: GaitParams | None = None, gate: InputGateParams | None = None,
                 grasp_guard: GraspGuardParams | None = None, wbc: Mapping[str, Any] | None = None):
        self.robot = robot
        self.params = params or RoleParams()
        self.gait = gait or GaitParams(step_width_m=robot.foot_separation_m)
        self.gate = InputGate(gate)
        self.grasp_guard = GraspGuard(grasp_guard)
        dt = CONTROL_PERIOD_S
        f_z = -0.5 * self.params.nominal_object_mass_kg * GRAVITY_MPS2          # on both hands of this robot (eta)
        self.agent = Agent(robot, self.gait, planner=None, params=AgentParams(vertical_hand_force_n=f_z),
                           wbc_overrides=wbc)
        self._data = robot.model.createData()
        self._hand_ids = [robot.frame_id(f) for f in robot.hand_frames]
        self._sole_ids = [robot.frame_id(f) for f in robot.sole_frames]
        # the wrist sensor carries the hand link alone (its own body in the simulator and on the robot)
        self._hand_mass_kg = [robot.link_mass_kg(f) for f in robot.hand_frames]
        self._hand_weight_n = [np.array([0.0, 0.0, m * GRAVITY_MPS2]) for m in self._hand_mass_kg]   # (0, 0, m g)
        self.force_filter = LowPassFilter(self.params.force_cutoff_hz, dt, (2, 3))
        r_ref = self._standing_hands_local()
        self.hands = [HandAdmittance(admittance, dt, r_ref[k]) for k in range(2)]
        self.r_ref_local = r_ref
        f_hand = -0.25 * self.params.nominal_object_mass_kg * GRAVITY_MPS2      # a quarter of the weight per hand
        self.nominal_hand_force_world = np.array([[0.0, 0.0, f_hand], [0.0, 0.0, f_hand]])
        for h in self.hands:
            h.f_ref_world3 = self.nominal_hand_force_world[0].copy()
        self._walking = False
        self.frame: LocalFrame | None = None
        self._frame_t_s: float | None = None
        self.frame_velocity_mps = np.zeros(3)   # o_F' (world, ground plane): F's origin moves as the feet step
        self.solver_failures = 0
        self.consecutive_failures = 0
        self.stops = 0                       # times stepping was stopped by a hold
        self._good_since_s = 0.0             # inputs and solvers good since then
        self._weighed: list[np.ndarray] = []  # filtered hand forces while standing (world frame)
        self.measured_load_n: np.ndarray | None = None   # (2,) vertical force per hand used as f_bar once weighed
        self.measured_hands_local: np.ndarray | None = None   # (2, 3) the hands in F above the ground, last tick
        self._last_frame: SensorData | None = None
        self._measured_qv: tuple[np.ndarray, np.ndarray] | None = None   # (q, v) of the tick's sensors

    def _standing_hands_local(self) -> np.ndarray:
        m, d, q = self.robot.model, self._data, self.robot.q_standing
        pin.framesForwardKinematics(m, d, q)
        soles = [d.oMf[s].translation for s in self._sole_ids]
        frame = local_frame(soles[0][:2], soles[1][:2], mean_yaw(yaw_of_matrix(d.oMf[self._sole_ids[0]].rotation),
                                                                 yaw_of_matrix(d.oMf[self._sole_ids[1]].rotation)))
        ground = 0.5 * (soles[0][2] + soles[1][2])
        return np.array([frame.to_local(d.oMf[h].translation - [0, 0, ground]) for h in self._hand_ids])

    def hand_forces_world(self, sensors: SensorData) -> np.ndarray:
        """Force of the object on each hand, world frame, from the wrist sensors (site = hand frame).

        The sensor reports the force its parent (the wrist) exerts on the hand; at the hand
        f_object = -R f_sensor - m_hand g (the hand's own weight is compensated).
        """
        q, v = q_from_sensors(sensors)
        self._measured_qv = (q, v)           # this tick's (q, v), handed to the agent's tick
        m, d = self.robot.model, self._data
        pin.framesForwardKinematics(m, d, q)
        out = np.empty((2, 3))
        hands = [d.oMf[h] for h in self._hand_ids]
        self._measured_hands_world = np.array([hand.translation for hand in hands])
        for k, hand in enumerate(hands):
            out[k] = -hand.rotation @ sensors.wrist_force_n[k] + self._hand_weight_n[k]
        return out

    def use_measured_load(self, force_z_per_hand_n: np.ndarray) -> None:
        """Take the weighed vertical force on each hand as f_bar: the admittance rest force, the known load
        of the WBC and the f_z of eta (Sect. III: a nominal value of the vertical force)."""
        fz = np.minimum(np.asarray(force_z_per_hand_n, dtype=float).reshape(2), 0.0)   # a hanging load only
        self.measured_load_n = fz
        self.nominal_hand_force_world = np.array([[0.0, 0.0, fz[0]], [0.0, 0.0, fz[1]]])
        for k, h in enumerate(self.hands):
            h.f_ref_world3 = self.nominal_hand_force_world[k].copy()
        self.agent.set_vertical_hand_force(float(fz.sum()))

    def _wbc_load(self) -> np.ndarray:
        """The load the WBC carries as a known force: the nominal one; with the measured f_z model
        (:attr:`coop_control.agent.AgentParams.lip_force`) and ``wbc_measured_load``, its vertical part the measured
        force as the agent low-passed it for its LIP (``AgentParams.lip_force_cutoff_hz``)."""
        slow = self.agent.measured_vertical_force_n
        if (self.agent.p.lip_force != 'measured' or not self.params.wbc_measured_load or self.grasp_guard.released
                or slow is None):
            return self.nominal_hand_force_world
        out = self.nominal_hand_force_world.copy()
        out[:, 2] = np.minimum(slow, 0.0)
        return out

    def _stop_stepping(self, com_weight: float | None = None) -> None:
        """If walking: the step in the air lands, then the robot stands (Agent.stop_walking)."""
        if self._walking:
            self.agent.stop_walking(com_weight=com_weight)
            self._walking = False
            self.stops += 1

    def _let_go(self) -> None:
        """The hands open: nothing is carried any more; stepping stops at the next double support, for good,
        and the robot stands where it is, tracking its CoM stiffly (it let go in the middle of a disturbance)."""
        self._stop_stepping(com_weight=self.params.let_go_com_weight)
        self.nominal_hand_force_world = np.zeros((2, 3))
        for h in self.hands:
            h.f_ref_world3 = np.zeros(3)

    def _frame_from_agent(self, t_s: float) -> LocalFrame:
        left, right = self.agent.footsteps_now(t_s)
        plan = self.agent.plan
        support_yaw = plan.steps[0].theta if plan is not None else mean_yaw(left.theta, right.theta)
        return local_frame(left.position, right.position, support_yaw)

    def _frame_origin_velocity(self, frame: LocalFrame, t_s: float) -> np.ndarray:
        """``o_F'`` over the last control period (zero on the first tick and after a gap). The hands' world velocity
        reference is the derivative of their target ``o_F + R_F r``: ``o_F' + R_F r'``; R_F (the support foot's
        yaw) is constant between support changes and its change at one is a relabelling, not a motion."""
        prev, prev_t = self.frame, self._frame_t_s
        if prev is None or prev_t is None or not 0.0 < t_s - prev_t <= 1.5 * CONTROL_PERIOD_S:
            return np.zeros(3)
        return (frame.origin3 - prev.origin3) / (t_s - prev_t)

    def plan_footsteps(self, t_s: float, frame: LocalFrame) -> tuple[FootstepPlan | None, float]:
        """The role's new plan (None: keep the agent's) and the time it took (ms)."""
        raise NotImplementedError

    vertical_force_change: Callable[[np.ndarray], np.ndarray] | None = None
    """``change(times_s)``: how this role knows the vertical force on its hands will change from now (N; None: it
    does not know), for the time-varying LIP (:attr:`coop_control.agent.AgentParams.lip_force`)."""

    def report(self) -> tuple[np.ndarray, float, np.ndarray]:
        """What the gait state reports of the planner: Delta p (xy), Delta theta and the hand error (xy)."""
        return np.zeros(2), 0.0, np.zeros(2)

    def tick(self, raw: SensorData) -> RoleOutput | None:
        """One control period; None until the first valid state arrived (nothing to command yet)."""
        sensors = self.gate.filter(raw)
        if sensors is None:
            return None
        self._last_frame = raw
        return self._tick(sensors)

    def tick_without_sensors(self, t_s: float) -> RoleOutput | None:
        """A control period with no new sensor data (a dropped stream): hold, on the last good values."""
        if self._last_frame is None:
            return None
        held = self.gate.held_frame(t_s, self._last_frame)
        return None if held is None else self._tick(held)

    def _tick(self, sensors: SensorData) -> RoleOutput:
        t = float(sensors.t_s)
        forces = self.force_filter.update(self.hand_forces_world(sensors))
        self.agent.set_measured_vertical_force(forces[:, 2], self.vertical_force_change)
        stale, held_input = self.gate.stale(t), self.gate.state_held(t)
        # the guard judges trusted, continuous force readings only: not on held values, nor while the force filter
        # settles after a gap (a returning stream shows the force that built up meanwhile, for about 0.1 s)
        trusted = not stale and t - self._good_since_s >= self.params.resume_after_s
        was_released = self.grasp_guard.released
        yaw = self.frame.yaw if self.frame is not None else 0.0
        if t >= self.params.settle_s and trusted and self.grasp_guard.update(t, forces, self.nominal_hand_force_world,
                                                                               yaw):
            if not was_released:
                self._let_go()
        released = self.grasp_guard.released
        hold = stale or released or self.consecutive_failures >= self.params.max_consecutive_failures
        if hold:
            self._good_since_s = t
            self._stop_stepping()
        first = self.frame is None
        if first:
            self.agent.tick(sensors, measured_qv=self._measured_qv)   # measure the feet once (command discarded)
        frame = self._frame_from_agent(t)
        self.frame_velocity_mps = self._frame_origin_velocity(frame, t)
        self.frame, self._frame_t_s = frame, t
        self.measured_hands_local = frame.to_local(self._measured_hands_world - (0.0, 0.0, self.agent._ground_z))
        if first:
            # the hands' rest positions r_bar are where they hold the object now (any grasp: side by side on a
            # table, one above the other on a bar's handle), measured in F like everything the robot knows
            self.r_ref_local = self.measured_hands_local.copy()
            self.grasp_guard.set_grasp(self.r_ref_local)
            for k, h in enumerate(self.hands):
                h.set_reference(self.r_ref_local[k])
                h.reset()
        settle = self.params.settle_s
        if self.params.weigh_object and self.measured_load_n is None and self.params.weigh_from_s <= t < settle:
            self._weighed.append(forces[:, 2].copy())
        rested = self.stops == 0 or t - self._good_since_s >= self.params.resume_after_s
        if (t >= settle and not self._walking and not self.agent.walking and self.params.walk and not hold
                and rested):
            if self.measured_load_n is None and self._weighed:
                self.use_measured_load(np.mean(self._weighed, axis=0))
            self.agent.start_walking(t, Foot.RIGHT)
            self._walking = True
        if t >= settle:
            for k in range(2):
                self.hands[k].step(forces[k], frame)
        footstep_ms = 0.0
        if self._walking and not hold:
            plan, footstep_ms = self.plan_footsteps(t, frame)
            if plan is not None:
                self.agent.plan = plan
        hand_pos = np.array([h.r for h in self.hands])
        hand_vel = np.array([h.r_dot for h in self.hands])
        ground = self.agent._ground_z
        targets = frame.to_world(hand_pos) + (0.0, 0.0, ground)
        velocities = frame.vector_to_world(hand_vel) + self.frame_velocity_mps
        # the WBC carries the nominal load as a known force; feeding the measured force back through the
        # stiff grasp is an algebraic loop that destabilises both robots
        out = self.agent.tick(sensors, hand_targets_world=targets, hand_velocities_world=velocities,
                              hand_forces_world=self._wbc_load(), measured_qv=self._measured_qv, held=held_input)
        if out.mpc_ok and out.command.ok:
            self.consecutive_failures = 0
        else:
            self.consecutive_failures += 1
            self.solver_failures += 1
        delta_p, delta_theta, err = self.report()
        support = 2
        if out.contact == (True, False):
            support = int(Foot.LEFT)
        elif out.contact == (False, True):
            support = int(Foot.RIGHT)
        return RoleOutput(out, delta_p, delta_theta, err, forces, hand_pos, footstep_ms, self.gate.rejected,
                          self._walking and not hold, support, self.solver_failures, hold, released)
