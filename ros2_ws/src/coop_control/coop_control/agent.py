"""One control tick of a walking humanoid: sensors in, joint command out (no ROS).

Pipeline per tick (paper Sect. V): footstep plan (a planner object, duck-typed
``.plan(t_s, current_plan, *planner_args) -> FootstepPlan``) -> IS-MPC (CoM/ZMP reference; the DCM
generator of :mod:`coop_control.dcm` as its fallback) -> swing-foot trajectory -> whole-body QP. The MPC
is fed its own reference state (CoM, CoM velocity, ZMP) as in the paper ("the resulting CoM position and
velocity are used as references"); the WBC closes the loop on the measured state. :meth:`Agent.tick`
runs the steps in order: measure, standing reference or (plan, MPC start state, CoM generator, WBC CoM
reference, swing), hand targets, WBC solve.

Modes: *standing* (no plan; CoM held above where it was, both feet in contact) and *walking*
(after :meth:`Agent.start_walking`). Every landed footstep is recorded with its plan
(:attr:`Agent.landings`) for metrics. The agent ticks every :data:`coop_control.constants.CONTROL_PERIOD_S`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from coop_control.constants import CONTROL_PERIOD_S, GRAVITY_MPS2
from coop_control.dcm import DcmGenerator
from coop_control.filters import LowPassFilter
from coop_control.footstep import (
    Foot,
    Footstep,
    FootstepPlan,
    GaitParams,
    gait_phase,
    initial_plan,
    retime_support,
    shift_footsteps,
    shift_plan,
)
from coop_control.ismpc import IsMpc, MpcParams, MpcState
from coop_control.lip import pendulum_frequency
from coop_control.observer import DisturbanceObserver, ObserverParams
from coop_control.params import ParameterError, Params, require_non_negative, require_positive
from coop_control.robot_model import RobotModel
from coop_control.rotations import cross3, mean_yaw, rotation_z, yaw_of_matrix
from coop_control.sensors import q_from_sensors
from coop_control.swing import swing_pose
from coop_control.wbc import JointCommand, WbcParams, WbcTargets, WholeBodyController
from coop_control.zmp import sole_zmp_xy

MPC_STATES = ('reference', 'measured', 'blend', 'observer')
LIP_FORCES = ('nominal', 'measured')


@dataclasses.dataclass(frozen=True)
class AgentParams(Params):
    """Agent-level settings.

    ``mpc_state`` is what the MPC starts from each tick: ``'observer'`` (the default; the paper's robust IS-MPC
    [13]: the disturbance observer's CoM position and velocity, estimated from the measured CoM position and velocity
    and the ZMP of the sole force/torque sensors, and its w_hat in the stability constraint, c_w = w_hat / eta^2;
    with the WBC weights of :func:`wbc_params_for`), ``'reference'`` (its own previous output, open loop, with
    the nominal load's disturbance fed forward), ``'measured'`` (the measured CoM position and velocity) or
    ``'blend'`` (the reference moved by ``mpc_feedback_gain`` towards the measured state each tick). The ZMP the MPC
    starts from is its own previous one (the input is the ZMP velocity). In the closed-loop modes the WBC is given
    the MPC state at t_k (not its prediction at t_k + delta) with the LIP acceleration of the ZMP planned over [t_k,
    t_k + delta]. With ``'observer'`` and ``load_feedforward`` the observer's w_hat starts from the known load's
    disturbance. ``observer_zmp``: see :meth:`Agent._observer_zmp`. ``observer_w_in_mpc`` False keeps the observer's
    state as the start but plans against w = 0 (what the disturbance estimate is worth).

    ``load_feedforward``: the known object load (``hand_forces_world``) enters the MPC as the disturbance it
    causes (eq. 1), so the CoM plans to lean against it; without it the whole-body QP has to find that offset
    within the soles alone. Standing from t = 0, the CoM reaches that lean over ``load_feedforward_ramp_s``.

    ``feasibility_blend`` (closed loops only): when the IS-MPC is infeasible from the measured (estimated) state
    (after a push the DCM can lie where no ZMP in the moving boxes brings it back with the footsteps fixed), it is
    solved again from the reference state moved only these fractions of the way to the measured one, with w_hat
    blended the same way from the w the reference was planned with; the first feasible one is used, and the WBC
    tracks that state, so its CoM feedback acts on the rest of the error as in the open loop. When none is
    feasible, the QP with the stability constraint made soft (``relaxed_stability_weight`` on its violation,
    :attr:`MpcParams.stability_slack_weight`) gives the ZMP plan that comes nearest, from the last state tried.

    ``support_end_shifts_s`` (closed loops only; beyond the paper: feasibility-driven step timing, as Smaldone et
    al. adapt IS-MPC's step durations): when the IS-MPC is infeasible from the measured state, from the partial
    ``feasibility_blend`` starts and in the longer box, before the reference state (fraction 0), the current support's
    end (``steps[1]``'s landing, every later step with it, :func:`retime_support`) is moved by
    each of these shifts in turn, and the first plan the IS-MPC can start from the measured state with is kept (the
    planners replan from it). A landing stays at least ``retime_min_swing_left_s`` ahead and at least
    ``retime_min_single_support_s`` after the single support began. A push can leave the DCM where the next
    footstep, fixed in its kinematic region, cannot catch it at the planned time, but can a little sooner or later:
    the carrying follower of s1 pushed 42 N towards +y at 6 s lands its far foot 0.2 s sooner (-0.1 s on two ticks
    of the push), stays 0.3 s longer on it (+0.2, +0.1) while the DCM comes back inside, and falls on the planned
    timing. An earlier landing is asked for 0.1 s at a time: with -0.2 s among the shifts, a follower's landing made
    0.2 s earlier at once felled it, or made its guard let go, in 3 of the closed loop's 60 two-robot Monte Carlo
    runs (heavy bars; each run's only follower retiming; all three carry on without it). () turns it off.

    ``ankle_centred_zmp`` centres the IS-MPC ZMP box (``MpcParams.zmp_offset_x_m``) in the CoP range of each sole
    where the ankle pitch torque of the robot's weight plus the nominal load stays within its limit
    (:meth:`Agent.ankle_zmp_offset_m`): 2 mm towards the heel unloaded, 12 mm with 7.5 kg on the hands (the G1's
    ankle axis is 3.5 cm behind the sole centre, 35 N m).

    ``closed_loop_zmp_box_x_m``: in the closed loops, when the partial ``feasibility_blend`` starts are infeasible,
    the IS-MPC is solved from the measured state with its box along each sole this long (the paper's 7 cm,
    ``MpcParams.zmp_box_x_m``, otherwise) before the reference state (fraction 0) is used. Started from the measured
    state, the plan of a carrier pulled along by its partner, or leaning against a heavy load, needs more of the sole
    than 7 cm: the planned ZMP sat on the box's edge for a whole horizon, a w_hat 0.04 m/s^2 above the one planned with
    made the QP infeasible (a 14.8 kg table, and a 5.5 kg one at 0.12 m/s), and the reference state the loop then
    ran on drifted away from the robot until it fell or let go. 10 cm, centred as ``ankle_centred_zmp`` puts it,
    stays within the CoP range the ankle pitch limit allows with 7.5 kg on the hands (-7.7 to +5.3 cm). The 7 cm
    box stays first. Measured (``scripts/monte_carlo.sh --runs 20 --mpc-state observer``, seeds 0, 1, 2, and the
    human-led follower's lateral push, ``scripts/push_sweep.sh --no-walking --modes observer --max 120``): this retry
    at once, 60 / 60 and 39 N; only after 0.3 s on the reference, 36 / 40 (seeds 0 and 2); the 10 cm box always,
    60 / 60 and 26 N; the 7 cm box only, 55 / 60 (and the follower survives 60 N towards +y).

    ``lip_force`` (an extension beyond the paper, its ref. [20]): the f_z of the IS-MPC's prediction model.
    ``'nominal'``: the paper's, ``vertical_hand_force_n`` (the weighed or nominal load), eta constant. ``'measured'``:
    the force last given to :meth:`Agent.set_measured_vertical_force` (the role's filtered wrist forces, low-passed
    once more at ``lip_force_cutoff_hz``) and, where
    the agent knows how it will change (a lift), that change along the horizon: a time-varying LIP, eta_k per sample
    of the horizon and the tail (:meth:`coop_control.ismpc.IsMpc.set_eta_profile`), and (``lip_load_moment``) the
    feed-forward of the load's moment (``load_feedforward``) with the measured vertical forces. The eta profile is
    updated only when it moves by more than ``lip_eta_tolerance`` (relative) from the one in use. In the closed loops
    the disturbance observer estimates against the profile's first eta (:meth:`DisturbanceObserver.set_eta`); the
    DCM fallback keeps the nominal eta.
    """

    vertical_hand_force_n: float = 0.0      # nominal f_z of the object on the hands (negative: hanging load)
    hands_follow_body: bool = True          # default hand targets: standing offset carried with the CoM/yaw ref
    com_generator: str = 'auto'             # 'ismpc', 'dcm' (ZMP on the moving-box centre), 'auto' (dcm if MPC fails)
    dcm_preview_s: float = 2.5              # horizon of the DCM generator's reference
    mpc_state: str = 'observer'             # the MPC's start state: one of MPC_STATES (class docstring)
    load_feedforward: bool = True           # the known object load enters the MPC as a disturbance (eq. 1)
    posture_from_start: bool = True         # posture task reference: the joint angles of the first tick
    load_feedforward_ramp_s: float = 0.5    # standing from t = 0: the CoM leans back against the load this gradually
    mpc_feedback_gain: float = 0.2          # 'blend': fraction of (measured - reference) CoM state per tick
    observer_zmp: str = 'measured'          # the observer's ZMP: 'measured' (sole F/T sensors) or 'planned'
    ankle_centred_zmp: bool = True          # ZMP box centred where the ankle pitch limit allows (class docstring)
    closed_loop_zmp_box_x_m: float = 0.10   # closed loops: the box of the measured-state retry (class docstring)
    feasibility_blend: tuple[float, ...] = (0.5, 0.25, 0.0)  # closed loop, QP infeasible: retry these fractions
    support_end_shifts_s: tuple[float, ...] = (0.1, -0.1, 0.2, 0.3)  # closed loop, infeasible: retime (class doc)
    retime_min_swing_left_s: float = 0.08   # a retimed landing is at least this far ahead
    retime_min_single_support_s: float = 0.12   # ... and this long after the single support began
    relaxed_stability_weight: float = 1e6   # closed loop, no retry feasible: soft stability QP (m^-2; 0: off)
    observer_w_in_mpc: bool = True          # 'observer': w_hat in c_w (False: w = 0 planned, for comparison)
    lip_force: str = 'nominal'              # f_z of the MPC's LIP: one of LIP_FORCES (class docstring)
    lip_eta_tolerance: float = 5e-3         # 'measured': a new eta profile once eta moves this much (relative)
    lip_force_cutoff_hz: float = 0.5        # 'measured': the wrist forces low-passed once more at this cutoff
    lip_load_moment: bool = False           # 'measured': the load's moment (w feed-forward) of the measured f_z too
    restand_foot_move_m: float = 0.02       # standing after a stop: a foot down this far away re-centres the CoM
    grounded_sole_m: float = 0.005          # a sole this near the ground height is down (restand_foot_move_m)

    def validate(self) -> None:
        require_positive(self, 'dcm_preview_s', 'closed_loop_zmp_box_x_m', 'restand_foot_move_m', 'grounded_sole_m')
        if self.lip_force not in LIP_FORCES:
            raise ParameterError('lip_force', f'must be one of {LIP_FORCES}, got {self.lip_force!r}')
        require_non_negative(self, 'lip_eta_tolerance')
        require_positive(self, 'lip_force_cutoff_hz')
        if self.com_generator not in ('ismpc', 'dcm', 'auto'):
            raise ParameterError('com_generator', f"must be 'ismpc', 'dcm' or 'auto', got {self.com_generator!r}")
        if self.mpc_state not in MPC_STATES:
            raise ParameterError('mpc_state', f'must be one of {MPC_STATES}, got {self.mpc_state!r}')
        if not 0.0 < self.mpc_feedback_gain <= 1.0:
            raise ParameterError('mpc_feedback_gain', f'must be in (0, 1], got {self.mpc_feedback_gain!r}')
        if any(not 0.0 <= f < 1.0 for f in self.feasibility_blend):
            raise ParameterError('feasibility_blend', f'fractions must be in [0, 1), got {self.feasibility_blend!r}')
        require_non_negative(self, 'relaxed_stability_weight', 'retime_min_swing_left_s',
                             'retime_min_single_support_s')
        if any(s == 0.0 for s in self.support_end_shifts_s):
            raise ParameterError('support_end_shifts_s', f'shifts must not be 0, got {self.support_end_shifts_s!r}')
        if self.observer_zmp not in ('measured', 'planned'):
            raise ParameterError('observer_zmp', f"must be 'measured' or 'planned', got {self.observer_zmp!r}")


def add_mpc_state_argument(parser) -> None:
    """``--mpc-state``, the command-line option of every runner and agent node: :attr:`AgentParams.mpc_state`
    (None when not given: the agents keep their default)."""
    parser.add_argument('--mpc-state', choices=MPC_STATES, default=None,
                        help="what the IS-MPC starts from each tick: observer (the paper's robust IS-MPC closed on "
                             "the disturbance observer), reference (open loop), measured, blend "
                             f"(default {AgentParams().mpc_state})")


def wbc_params_for(mpc_state: str, overrides: Mapping[str, Any] | None = None) -> WbcParams:
    """The whole-body QP weights an agent uses unless given others: the closed loops (every ``mpc_state`` but
    ``'reference'``) need the QP to realise the CoM acceleration the MPC plans from the measured state
    (:meth:`WbcParams.lip_tracking`; with the default weights the robot falls within a few steps), the open loop
    keeps the default weights. ``overrides`` (the agent's own, :meth:`WbcParams.overrides_from_dict`) are set over
    either."""
    base = WbcParams() if mpc_state == 'reference' else WbcParams.lip_tracking()
    return base.replace(**overrides) if overrides else base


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
    com_acceleration_ref_mps2: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))  # to the WBC
    w_hat_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))   # w planned against (eq. 1)
    mpc_state: str = ''                     # AgentParams.mpc_state
    footstep_shift_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))  # IS-MPC moved steps[1:]
    mpc_feasibility: float = 1.0            # fraction of the measured correction the MPC started from (closed loop)
    mpc_relaxed: bool = False               # the soft-stability QP gave the plan (no feasible start)
    support_end_shift_s: float = 0.0        # the current support's end moved this tick (s; AgentParams doc)


@dataclasses.dataclass
class Measurement:
    """The measured CoM and soles of one tick (world frame)."""

    com_m: np.ndarray               # (3,)
    com_velocity_mps: np.ndarray    # (3,)
    sole_position_m: np.ndarray     # (2, 3) left, right
    sole_yaw_rad: np.ndarray        # (2,)
    zmp_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.full(2, np.nan))  # sole F/T sensors' ZMP
    sole_sensors: bool = False      # the sole force/torque sensors gave a reading


@dataclasses.dataclass
class ComReference:
    """What the WBC's CoM and orientation tasks track this tick, and the ZMP behind it."""

    position_m: np.ndarray          # (3,)
    velocity_mps: np.ndarray        # (3,)
    acceleration_mps2: np.ndarray   # (3,)
    zmp_xy: np.ndarray              # (2,)
    yaw_rad: float = 0.0            # torso, pelvis and default hand orientation


@dataclasses.dataclass
class GeneratorOutput:
    """One step of the CoM generator (IS-MPC or DCM): the reference state at t + delta."""

    com_xy: np.ndarray
    com_velocity_xy: np.ndarray
    com_acceleration_xy: np.ndarray
    zmp_xy: np.ndarray
    mpc_ok: bool
    mpc_ms: float
    footstep_shift_xy: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))  # IS-MPC moved steps[1:]
    start: np.ndarray | None = None         # (3, 2) the state the generator started from
    w_xy: np.ndarray | None = None          # the disturbance it planned against
    feasibility: float = 1.0                # AgentParams.feasibility_blend fraction used (1: the measured state)
    relaxed: bool = False                   # the soft-stability QP gave the plan
    support_end_shift_s: float = 0.0        # the current support's end moved by this (AgentParams.support_end_shifts_s)


@dataclasses.dataclass
class FootTargets:
    """The WBC's foot references: which soles are in contact, and the pose and motion of a swinging one."""

    contact: tuple[bool, bool]
    position_m: np.ndarray          # (2, 3)
    rotation: np.ndarray            # (2, 3, 3)
    velocity: np.ndarray            # (2, 6) linear, angular
    acceleration: np.ndarray        # (2, 6)

    @classmethod
    def standing(cls, m: Measurement) -> FootTargets:
        """Both soles in contact where they are."""
        return cls((True, True), m.sole_position_m.copy(), np.array([rotation_z(y) for y in m.sole_yaw_rad]),
                   np.zeros((2, 6)), np.zeros((2, 6)))


class Agent:
    """Planner + IS-MPC + swing + WBC for one robot. ``planner`` may be None (standing only)."""

    def __init__(self, robot: RobotModel, gait: GaitParams | None = None, planner: Any = None,
                 params: AgentParams | None = None, wbc_params: WbcParams | None = None,
                 mpc_params: MpcParams | None = None, observer_params: ObserverParams | None = None,
                 wbc_overrides: Mapping[str, Any] | None = None):
        self.robot = robot
        self.p = params or AgentParams()
        self.gait = gait or GaitParams(step_width_m=robot.foot_separation_m)
        self.planner = planner
        self.wbc_overrides = dict(wbc_overrides or {})   # set over the weights of every MPC state (wbc_params_for)
        self.wbc = WholeBodyController(robot, wbc_params or wbc_params_for(self.p.mpc_state, self.wbc_overrides))
        self._mpc_params = mpc_params or MpcParams()
        self._observer_params = observer_params or ObserverParams()
        self._measured_fz: tuple[np.ndarray, Callable | None] | None = None
        self._lip_force_filter = LowPassFilter(self.p.lip_force_cutoff_hz, CONTROL_PERIOD_S, 2)
        self.lip_profile_updates = 0            # eta profiles given to the IS-MPC ('measured')
        self.set_vertical_hand_force(self.p.vertical_hand_force_n)
        self.generator_used = ''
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
        self._stand_feet_xy: np.ndarray | None = None     # (2, 2) the soles the stand point was centred over (a stop)
        self.restands = 0                                 # stand points re-centred over moved feet
        self._ground_z = 0.0
        self._mpc_state: np.ndarray | None = None     # (3, 2): com, com velocity, zmp (reference)
        self._swing_key: float | None = None
        self._swing_start: tuple[np.ndarray, float] | None = None
        self._landed_key: float | None = None
        self._measured: Measurement | None = None
        self._walking_com_weight: float | None = None     # w_com to restore when walking starts after a stop
        self._stop_com_weight: float | None = None        # w_com to stand with after the requested stop
        self._stop_requested = False
        self._last_tick_s: float | None = None
        self._posture_q: np.ndarray | None = None     # None: the robot's standing posture
        self.skipped_tick_resets = 0           # times the MPC restarted from the measured CoM after skipped ticks
        self.support_retimings = 0             # ticks whose support end moved (AgentParams.support_end_shifts_s)
        self._footstep_shift = np.zeros(2)      # the IS-MPC's footstep adaptation during this support (world, m)
        self._footstep_shift_support: tuple | None = None     # (foot, start) of that support

    # ----------------------------------------------------------------- configuration and mode
    def footsteps_now(self, t_s: float) -> tuple[Footstep, Footstep]:
        """Measured feet as footsteps (left, right); at the origin before the first tick."""
        m = self._measured
        pos, yaw = (m.sole_position_m, m.sole_yaw_rad) if m is not None else (np.zeros((2, 3)), np.zeros(2))
        return (Footstep(float(pos[0, 0]), float(pos[0, 1]), float(yaw[0]), Foot.LEFT, t_s, self.gait.step_duration_s),
                Footstep(float(pos[1, 0]), float(pos[1, 1]), float(yaw[1]), Foot.RIGHT, t_s,
                         self.gait.step_duration_s))

    def start_walking(self, t_s: float, first_support: Foot = Foot.RIGHT, lead_s: float = 0.6) -> None:
        """Switch to walking: an initial plan (steps in place) from the measured feet whose first support
        starts ``lead_s`` later, so the CoM can start moving with the ZMP still between the feet. The MPC
        starts from the measured CoM (after a stop it need not be where it was told to stand)."""
        left, right = self.footsteps_now(t_s)
        self.plan = initial_plan(left, right, t_s + lead_s, self.gait, first_support)
        m = self._measured
        com = m.com_m if m is not None else np.zeros(3)
        vel = m.com_velocity_mps if m is not None else np.zeros(3)
        self._mpc_state = np.stack([com[:2], vel[:2], com[:2]])
        self._stop_requested = False
        self.mpc.reset()
        for mpc in (self._relaxed_mpc, self._long_box_mpc):
            if mpc is not None:
                mpc.reset()
        self._mpc_w = None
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
        n = sum(cross3(R @ r[k], f[k]) for k in range(2))
        s_n = np.array([n[1], -n[0]])                   # S: rotation by -pi/2
        return (s_n + z_c * f[:, :2].sum(axis=0)) / (self.robot.mass_kg * z_c)

    def set_mpc_state(self, mpc_state: str) -> None:
        """Switch :attr:`AgentParams.mpc_state` (before walking) together with the WBC weights it needs
        (:func:`wbc_params_for`, with the agent's own overrides)."""
        self.p = dataclasses.replace(self.p, mpc_state=mpc_state)
        self.wbc.p = wbc_params_for(mpc_state, self.wbc_overrides)
        self._relaxed_mpc = self._relaxed_generator()
        self._long_box_mpc = self._long_box_generator()
        self._lip_etas = None                       # the next tick gives the MPCs the measured profile

    def _relaxed_generator(self) -> IsMpc | None:
        """The IS-MPC with the soft stability constraint that a closed loop falls back on when no start is feasible
        (``relaxed_stability_weight``); None in the open loop, which never uses it."""
        if not self._closed_loop or self.p.relaxed_stability_weight <= 0:
            return None
        sole_cop_m = self.wbc.p.cop_margin * np.asarray(self.robot.foot_box_size_m[:2])
        params = dataclasses.replace(self.mpc.params, stability_slack_weight=self.p.relaxed_stability_weight,
                                     footstep_adaptation_m=(0.0, 0.0), zmp_offset_x_m=0.0,
                                     zmp_box_x_m=max(self.mpc.params.zmp_box_x_m, float(sole_cop_m[0])),
                                     zmp_box_y_m=max(self.mpc.params.zmp_box_y_m, float(sole_cop_m[1])))
        return IsMpc(params, self.gait, self.eta)

    def _long_box_generator(self) -> IsMpc | None:
        """The IS-MPC whose box along each sole is ``closed_loop_zmp_box_x_m`` long, that a closed loop tries from the
        measured state when the partial ``feasibility_blend`` starts are infeasible; None in the open loop, or where
        that box is no longer than the IS-MPC's own."""
        if not self._closed_loop or self.p.closed_loop_zmp_box_x_m <= self.mpc.params.zmp_box_x_m:
            return None
        params = dataclasses.replace(self.mpc.params, zmp_box_x_m=self.p.closed_loop_zmp_box_x_m)
        return IsMpc(params, self.gait, self.eta)

    def set_mpc_params(self, params: MpcParams) -> None:
        """New IS-MPC parameters; the MPC is rebuilt (kept across :meth:`set_vertical_hand_force`)."""
        self._mpc_params = params
        self.set_vertical_hand_force(self.p.vertical_hand_force_n)

    def set_vertical_hand_force(self, force_z_n: float) -> None:
        """The nominal vertical force of a carried object on both hands (negative: hanging), f_bar_z of eq. (2):
        it sets eta (``eta^2 = (m g - f_z) / (m z_c)``), so the IS-MPC, the fallback generator and the observer
        are rebuilt (while standing: their state is reset at :meth:`start_walking`)."""
        self.p = dataclasses.replace(self.p, vertical_hand_force_n=float(force_z_n))
        self.eta = pendulum_frequency(self.robot.mass_kg, self.robot.com_height_m, self.p.vertical_hand_force_n)
        mpc_params = self._mpc_params
        if self.p.ankle_centred_zmp:
            mpc_params = dataclasses.replace(mpc_params, zmp_offset_x_m=self.ankle_zmp_offset_m(force_z_n))
        self.mpc = IsMpc(mpc_params, self.gait, self.eta)
        self._relaxed_mpc = self._relaxed_generator()
        self._long_box_mpc = self._long_box_generator()
        self._mpc_w: np.ndarray | None = None     # the w the reference state was planned with
        mp = self.mpc.params
        self.dcm = DcmGenerator(self.eta, CONTROL_PERIOD_S, self.p.dcm_preview_s, self.gait.double_support_s,
                                (0.5 * mp.zmp_box_x_m, 0.5 * mp.zmp_box_y_m))
        self.observer = DisturbanceObserver(self._observer_params, self.eta, CONTROL_PERIOD_S)
        self._lip_etas: np.ndarray | None = None     # the eta profile the MPCs predict with ('measured')

    def set_measured_vertical_force(self, per_hand_z_n: np.ndarray,
                                    change_n: Callable[[np.ndarray], np.ndarray] | None = None) -> None:
        """The measured vertical force of the object on each hand now ((2,) N, negative: hanging; the role's filtered
        wrist forces), low-passed once more (``lip_force_cutoff_hz``: the load, not the gait-frequency exchange of
        the admittance), and ``change_n(times_s)``, where the agent knows it, how their sum will change from now
        (N, 0 at now): the f_z of the time-varying LIP (``lip_force = 'measured'``)."""
        self._measured_fz = (self._lip_force_filter.update(np.asarray(per_hand_z_n, dtype=float).reshape(2)),
                             change_n)

    @property
    def measured_vertical_force_n(self) -> np.ndarray | None:
        """The measured vertical force per hand ((2,) N) as :meth:`set_measured_vertical_force` low-passed it, or
        None before the first."""
        return None if self._measured_fz is None else self._measured_fz[0]

    def _update_lip(self, t_s: float) -> None:
        """``lip_force = 'measured'``: eta_k on the prediction grid from the measured f_z (and its known change),
        given to both IS-MPCs when it moved by more than ``lip_eta_tolerance`` from the profile in use."""
        if self.p.lip_force != 'measured' or self._measured_fz is None:
            return
        per_hand, change = self._measured_fz
        n = self.mpc.grid_samples
        fz = np.full(n, float(per_hand.sum()))
        if change is not None:
            fz = fz + np.asarray(change(t_s + CONTROL_PERIOD_S * np.arange(n)), dtype=float)
        # at most half the robot's weight pushing up (a model that stays a pendulum)
        fz = np.minimum(fz, 0.5 * self.robot.mass_kg * GRAVITY_MPS2)
        etas = np.asarray(pendulum_frequency(self.robot.mass_kg, self.robot.com_height_m, fz))
        if np.ptp(etas) <= self.p.lip_eta_tolerance * etas[0]:
            etas = np.full(n, etas[0])
        held = self._lip_etas
        if held is not None and np.max(np.abs(etas - held)) <= self.p.lip_eta_tolerance * held[0]:
            return
        self._lip_etas = etas
        self.lip_profile_updates += 1
        for mpc in (self.mpc, self._relaxed_mpc, self._long_box_mpc):
            if mpc is not None:
                mpc.set_eta_profile(etas)
        if self._closed_loop:
            self.observer.set_eta(float(etas[0]))       # w_hat against the model the IS-MPC plans with

    def _lip_hand_forces(self, hand_forces_world: np.ndarray | None) -> np.ndarray | None:
        """The hand forces whose moment the LIP's w feeds forward: the known ones, with ``lip_force = 'measured'``
        their vertical parts measured."""
        if (self.p.lip_force != 'measured' or not self.p.lip_load_moment or self._measured_fz is None
                or hand_forces_world is None):
            return hand_forces_world
        f = np.array(hand_forces_world, dtype=float).reshape(2, 3)
        f[:, 2] = self._measured_fz[0]
        return f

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

        ``com_weight``: the WBC's CoM task weight while standing, until walking starts again (None or not above the
        walking weight: unchanged; the closed loops' :meth:`WbcParams.lip_tracking` weight already stands stiff).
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

    # ----------------------------------------------------------------- tick
    def tick(self, sensors: Any, planner_args: tuple = (), hand_targets_world: np.ndarray | None = None,
             hand_velocities_world: np.ndarray | None = None,
             hand_forces_world: np.ndarray | None = None,
             measured_qv: tuple[np.ndarray, np.ndarray] | None = None, held: bool = False) -> TickOutput:
        """One control period. ``sensors`` has the :class:`~coop_control.sensors.SensorData` fields;
        ``hand_forces_world`` (2, 3), the measured force of a carried object on each hand, enters the WBC
        dynamics as a known load; ``measured_qv``: ``q_from_sensors(sensors)`` where the caller has it already
        (read only); ``held``: ``sensors`` are the last good values repeated (a dropped stream), which the closed
        loops do not correct their state with (:meth:`_mpc_start_state`)."""
        t0 = time.perf_counter()
        t = float(sensors.t_s)
        last_tick_s, self._last_tick_s = self._last_tick_s, t
        q, v = q_from_sensors(sensors) if measured_qv is None else measured_qv
        m = self._measure(q, v, sensors)
        self._init_from_first_tick(q, m)
        self._stop_if_requested(t)
        z_com = self._ground_z + self.robot.com_height_m
        mpc_ms, mpc_ok, feasibility, relaxed, end_shift = 0.0, True, 1.0, False, 0.0
        if self.plan is None:
            self._restand_if_a_foot_moved(m, held)
            ref, w_hat = self._standing_reference(t, m, hand_forces_world, z_com)
            feet = FootTargets.standing(m)
            footstep_shift = np.zeros(2)
        else:
            before = self.plan
            plan = self._keep_adapted_footsteps(before, self._update_plan(t, planner_args))
            reference = self._mpc_state.copy()
            self._update_lip(t)
            lip_forces = self._lip_hand_forces(hand_forces_world)
            start, w_hat = self._mpc_start_state(t, last_tick_s, m, plan, lip_forces, held)
            gen = self._generate_com(t, start, plan, w_hat, reference, lip_forces)
            start, w_hat = gen.start, gen.w_xy      # where the closed loop could start from (feasibility_blend)
            plan = self.plan                    # the MPC may have moved the next footsteps
            mpc_ms, mpc_ok, footstep_shift = gen.mpc_ms, gen.mpc_ok, gen.footstep_shift_xy
            feasibility, relaxed, end_shift = gen.feasibility, gen.relaxed, gen.support_end_shift_s
            ref = self._walking_reference(start, gen, w_hat, z_com)
            ref.yaw_rad, feet = self._swing(t, plan, m)
        hand_targets_world, hand_velocities_world = self._hand_targets(ref, hand_targets_world, hand_velocities_world)
        cmd = self._solve_wbc(q, v, ref, feet, hand_targets_world, hand_velocities_world, hand_forces_world)
        return TickOutput(command=cmd, plan=self.plan, com_ref_m=ref.position_m, com_m=m.com_m, zmp_ref_xy=ref.zmp_xy,
                          contact=feet.contact, mpc_ms=mpc_ms, wbc_ms=cmd.total_ms,
                          tick_ms=(time.perf_counter() - t0) * 1e3, mpc_ok=mpc_ok,
                          com_acceleration_ref_mps2=np.asarray(ref.acceleration_mps2, dtype=float).copy(),
                          w_hat_xy=np.zeros(2) if w_hat is None else np.asarray(w_hat, dtype=float).copy(),
                          mpc_state=self.p.mpc_state,
                          footstep_shift_xy=footstep_shift, mpc_feasibility=feasibility, mpc_relaxed=relaxed,
                          support_end_shift_s=end_shift)

    def _measure(self, q: np.ndarray, v: np.ndarray, sensors: Any) -> Measurement:
        """Measure: CoM position and velocity and the sole poses at the measured state ``(q, v)``, and the ZMP of the
        sole force/torque sensors (NaN without them or without contact)."""
        model, d = self.robot.model, self._data
        pin.forwardKinematics(model, d, q, v)
        pin.updateFramePlacements(model, d)
        com = pin.centerOfMass(model, d, pin.VELOCITY, False).copy()     # on the kinematics just computed
        vcom = d.vcom[0].copy()
        soles = [d.oMf[f] for f in self._sole_ids]
        pos = np.array([s.translation for s in soles])
        yaw = np.array([yaw_of_matrix(s.rotation) for s in soles])
        ground_z = self._ground_z if self._stand_com is not None else float(pos[:, 2].mean())
        zmp = sole_zmp_xy(sensors.sole_force_n, sensors.sole_torque_nm, [s.rotation for s in soles], pos, ground_z)
        sole_sensors = bool(np.all(np.isfinite(sensors.sole_force_n)) and np.all(np.isfinite(sensors.sole_torque_nm)))
        self._measured = Measurement(com, vcom, pos, yaw, zmp, sole_sensors)
        return self._measured

    def _init_from_first_tick(self, q: np.ndarray, m: Measurement) -> None:
        """On the first tick: the ground height and the standing CoM from the measured feet and CoM, and (with
        ``posture_from_start``) the posture task reference, so that the arms stay as they took the grasp."""
        if self._stand_com is not None:
            return
        self._ground_z = float(m.sole_position_m[:, 2].mean())
        self._stand_com = m.com_m.copy()
        if self.p.posture_from_start:
            self._posture_q = q.copy()

    def _stop_if_requested(self, t_s: float) -> None:
        """A requested stop happens at the first double support: stand centred over the feet where they are (as
        in the standing posture), with the standing CoM weight if one was asked for."""
        if not self._stop_requested or self.plan is None:
            return
        if gait_phase(self.plan, t_s, self.gait.double_support_s).double_support:
            self._stand_over_feet(self._measured)
            self.plan = None
            self._stop_requested = False
            if self._stop_com_weight is not None and self._walking_com_weight is None:
                self._walking_com_weight = self.wbc.p.w_com
                self.wbc.p = dataclasses.replace(self.wbc.p, w_com=max(self._stop_com_weight, self.wbc.p.w_com))
            self._swing_key = None

    def _stand_over_feet(self, m: Measurement) -> None:
        """The standing CoM centred over the measured feet (as in the standing posture), at its height."""
        pos, yaw = m.sole_position_m, m.sole_yaw_rad
        mid = 0.5 * (pos[0, :2] + pos[1, :2])
        offset = rotation_z(mean_yaw(float(yaw[0]), float(yaw[1])))[:2, :2] @ self._com_offset0[:2]
        self._stand_com = np.array([mid[0] + offset[0], mid[1] + offset[1], self._stand_com[2]])
        self._stand_feet_xy = pos[:, :2].copy()

    def _restand_if_a_foot_moved(self, m: Measurement, held: bool) -> None:
        """Standing after a stop: when a foot has come down elsewhere than where the robot stopped (it lifted while
        the robot held on old sensor values), stand centred over the feet as they are now, so that walking starts
        from a CoM above its feet (``restand_foot_move_m``; both soles on the ground, fresh measurements)."""
        if held or self._stand_feet_xy is None:
            return
        moved = float(np.max(np.linalg.norm(m.sole_position_m[:, :2] - self._stand_feet_xy, axis=1)))
        grounded = bool(np.all(np.abs(m.sole_position_m[:, 2] - self._ground_z) < self.p.grounded_sole_m))
        if moved > self.p.restand_foot_move_m and grounded:
            self._stand_over_feet(m)
            self.restands += 1

    def _standing_reference(self, t_s: float, m: Measurement, hand_forces_world: np.ndarray | None,
                            z_com: float) -> tuple[ComReference, np.ndarray | None]:
        """Standing reference: the CoM at rest above the standing point, the ZMP there; with ``load_feedforward``
        the CoM leans ``w / eta^2`` back against the known load (static balance ``0 = eta^2 (c - z) + w``),
        reached over ``load_feedforward_ramp_s`` from the start so that walking begins from the leaning posture.
        Also returns that w (None without the feed-forward)."""
        yaw_ref = mean_yaw(float(m.sole_yaw_rad[0]), float(m.sole_yaw_rad[1]))
        zmp = self._stand_com[:2].copy()
        lean, w = np.zeros(2), None
        if self.p.load_feedforward and hand_forces_world is not None:
            ramp = min(1.0, t_s / self.p.load_feedforward_ramp_s)
            w = self.load_disturbance(hand_forces_world, yaw_ref)
            lean = -ramp * w / self.eta**2
        com_ref = np.array([zmp[0] + lean[0], zmp[1] + lean[1], z_com])
        return ComReference(com_ref, np.zeros(3), np.zeros(3), zmp, yaw_ref), w

    def _update_plan(self, t_s: float, planner_args: tuple) -> FootstepPlan:
        """Plan: the planner's replan (if there is a planner), then the timeline shifted to ``t_s``."""
        if self.planner is not None:
            self.plan = self.planner.plan(t_s, self.plan, *planner_args)
        self.plan = shift_plan(self.plan, t_s)
        return self.plan

    def _keep_adapted_footsteps(self, before: FootstepPlan | None, plan: FootstepPlan) -> FootstepPlan:
        """The footsteps the IS-MPC moved (:attr:`MpcParams.footstep_adaptation_m`) stay moved until ``steps[1]``
        lands: a planner that replans ``steps[1]`` from its own inputs (the leader's task, the follower's hands)
        gets this support's accumulated shift again; one that kept ``steps[1]`` from the plan it was given (frozen
        in its swing) kept the shift with it."""
        support = (plan.steps[0].foot, plan.steps[0].t_start_s)
        if support != self._footstep_shift_support:
            self._footstep_shift_support = support
            self._footstep_shift = np.zeros(2)
            return plan
        if not np.any(self._footstep_shift) or len(plan.steps) < 2:
            return plan
        kept = (before is not None and len(before.steps) > 1 and before.steps[1].foot == plan.steps[1].foot
                and before.steps[1].x == plan.steps[1].x and before.steps[1].y == plan.steps[1].y)
        if not kept:
            self.plan = plan = shift_footsteps(plan, self._footstep_shift)
        return plan

    def _mpc_start_state(self, t_s: float, last_tick_s: float | None, m: Measurement, plan: FootstepPlan,
                         hand_forces_world: np.ndarray | None,
                         held: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """MPC state: the (3, 2) state (com, com velocity, zmp) the CoM generator starts from, per ``mpc_state``,
        and the disturbance ``w_hat`` it plans against (the observer's estimate, or the known object load with
        ``load_feedforward``; None: none). After skipped ticks (real-time mode on a slow host) the reference state
        has lost its timeline, so it restarts from the measured CoM, as at the start of walking. On ``held``
        measurements (a dropped stream repeats its last values) a closed loop starts from its own reference state
        against the w it was planned with, as the open loop does, and its observer is not updated: a CoM that seems
        to stand still while the plan moves would read as a disturbance."""
        com, vcom = m.com_m, m.com_velocity_mps
        st = self._mpc_state.copy()
        if held and self._closed_loop:
            return st, self._mpc_w
        if last_tick_s is not None and t_s - last_tick_s > 1.5 * CONTROL_PERIOD_S:
            st[0], st[1] = com[:2], vcom[:2]
            self.skipped_tick_resets += 1
        w_hat = None
        if self.p.mpc_state == 'measured':
            st[0], st[1] = com[:2], vcom[:2]
        elif self.p.mpc_state == 'blend':
            g = self.p.mpc_feedback_gain
            st[0] += g * (com[:2] - st[0])
            st[1] += g * (vcom[:2] - st[1])
        elif self.p.mpc_state == 'observer':
            # w_hat starts from the nominal load's disturbance (with load_feedforward), as the open loop plans with it
            if self.observer.state is None and self.p.load_feedforward and hand_forces_world is not None:
                self.observer.reset(self.load_disturbance(hand_forces_world, plan.steps[0].theta))
            w_hat = self.observer.update(com[:2], vcom[:2], self._observer_zmp(m, st[2]))
            if not self.p.observer_w_in_mpc:
                w_hat = np.zeros(2)
            est = self.observer.state
            if est is not None:
                st[0], st[1] = est[0], est[1]
            elif np.all(np.isfinite(com[:2])) and np.all(np.isfinite(vcom[:2])):
                st[0], st[1] = com[:2], vcom[:2]    # no finite ZMP since the reset: the measured CoM state
        elif self.p.load_feedforward and hand_forces_world is not None:
            # the moment and horizontal push of the nominal object load (eq. 1), with the hands where the
            # standing posture holds them (not where the admittance moved them)
            w_hat = self.load_disturbance(hand_forces_world, plan.steps[0].theta)
        return st, w_hat

    def _observer_zmp(self, m: Measurement, planned_zmp_xy: np.ndarray) -> np.ndarray:
        """The ZMP the observer's LIP is driven with (``observer_zmp``): the sole sensors' (measured, the default:
        then w_hat is the disturbance the robot feels) or the planned one (the ZMP the WBC was asked for: where the
        WBC realises the plan, c'' = eta^2 (c - z_planned) + w_hat holds for any w_hat, so w is unobservable and
        w_hat drifts). The planned one also where the robot has no sole sensors."""
        if self.p.observer_zmp == 'measured' and m.sole_sensors:
            return m.zmp_xy                 # NaN without contact: the observer skips that tick
        return planned_zmp_xy

    @property
    def _closed_loop(self) -> bool:
        return self.p.mpc_state != 'reference'

    def _generate_com(self, t_s: float, start: np.ndarray, plan: FootstepPlan, w_hat: np.ndarray | None,
                      reference: np.ndarray, known_forces: np.ndarray | None = None) -> GeneratorOutput:
        """MPC/DCM solve: one IS-MPC step from ``start``, or the DCM generator (``com_generator = 'dcm'``, or
        ``'auto'`` when the MPC fails); its state at t + delta becomes the next tick's reference state. In the closed
        loops an infeasible QP is solved again from starts nearer ``reference`` (``feasibility_blend``; before the
        reference itself, from the measured state in the longer box, ``closed_loop_zmp_box_x_m``, then with the
        current support's end moved, ``support_end_shifts_s``, :meth:`_retimed`), then from
        ``reference`` against the disturbance of the known hand load ``known_forces`` alone (with
        ``load_feedforward``; the open loop's plan: a measured
        disturbance no ZMP in the boxes can counter, such as a partner pulling a robot whose feet are held, is left
        to the whole-body QP and the hands' compliance rather than planned into a CoM that runs away), then with
        the soft stability constraint."""
        tm = time.perf_counter()
        res = None
        shift = np.zeros(2)
        feasibility, relaxed, end_shift = 1.0, False, 0.0
        if self.p.com_generator != 'dcm':
            res = self._mpc_step(self.mpc, t_s, start, plan, w_hat)
            if not res.ok and self._closed_loop:
                measured, w_measured = start, w_hat
                w_reference = self._mpc_w if self._mpc_w is not None else w_hat
                for feasibility in self.p.feasibility_blend:
                    if feasibility == 0.0 and self._long_box_mpc is not None:
                        res = self._mpc_step(self._long_box_mpc, t_s, measured, plan, w_measured)
                        if res.ok:
                            start, w_hat, feasibility = measured, w_measured, 1.0
                            break
                    if feasibility == 0.0:
                        retimed = self._retimed(t_s, measured, plan, w_measured)
                        if retimed is not None:
                            end_shift, plan, res = retimed
                            self.plan = plan
                            self.support_retimings += 1
                            start, w_hat, feasibility = measured, w_measured, 1.0
                            break
                    start = reference + feasibility * (measured - reference)
                    w_hat = None if w_measured is None else (
                        w_reference + feasibility * (w_measured - w_reference))
                    res = self._mpc_step(self.mpc, t_s, start, plan, w_hat)
                    if res.ok:
                        break
                if not res.ok and self.p.load_feedforward and known_forces is not None:
                    start, w_hat = reference, self.load_disturbance(known_forces, plan.steps[0].theta)
                    res = self._mpc_step(self.mpc, t_s, start, plan, w_hat)
                if not res.ok and self._relaxed_mpc is not None:
                    relaxed_res = self._mpc_step(self._relaxed_mpc, t_s, start, plan, w_hat)
                    if relaxed_res.ok:
                        res, relaxed = relaxed_res, True
        mpc_ok = True if res is None else res.ok
        if res is not None and (res.ok or self.p.com_generator == 'ismpc'):
            c, cv, ca, zmp = res.com, res.com_velocity, res.com_acceleration, res.zmp.copy()
            self.generator_used = 'ismpc'
            if np.any(res.footstep_shift_xy):
                shift = res.footstep_shift_xy.copy()
                self.plan = shift_footsteps(plan, shift)
                self._footstep_shift += shift
        else:
            c, cv, ca, zmp = self.dcm.step(t_s, start[0], start[1], plan)
            self.generator_used = 'dcm'
        mpc_ms = (time.perf_counter() - tm) * 1e3
        self._mpc_state = np.stack([c, cv, zmp])
        self._mpc_w = None if w_hat is None else np.asarray(w_hat, dtype=float).copy()
        return GeneratorOutput(c, cv, ca, zmp, mpc_ok, mpc_ms, shift, start, w_hat, feasibility, relaxed, end_shift)

    def _retimed(self, t_s: float, start: np.ndarray, plan: FootstepPlan, w_hat: np.ndarray | None):
        """(end shift, plan, MPC result) of the first of ``support_end_shifts_s`` whose retimed plan the IS-MPC can
        start from ``start`` with, within the landing limits (class :class:`AgentParams`); None when there is none,
        or when the plan has no step after the next (the walk is ending: nothing to retime against)."""
        if len(plan.steps) < 3:
            return None
        p = self.p
        s0, landing = plan.steps[0], plan.steps[1].t_start_s
        earliest = max(t_s + p.retime_min_swing_left_s,
                       s0.t_start_s + self.gait.double_support_s + p.retime_min_single_support_s)
        for end_shift in p.support_end_shifts_s:
            if landing + end_shift < earliest:
                continue
            retimed = retime_support(plan, end_shift)
            res = self._mpc_step(self.mpc, t_s, start, retimed, w_hat)
            if res.ok:
                return end_shift, retimed, res
        return None

    @staticmethod
    def _mpc_step(mpc: IsMpc, t_s: float, start: np.ndarray, plan: FootstepPlan, w_hat: np.ndarray | None):
        return mpc.step(t_s, MpcState(start[0].copy(), start[1].copy(), start[2].copy()), plan, w_hat)

    def _walking_reference(self, start: np.ndarray, gen: GeneratorOutput, w_hat: np.ndarray | None,
                           z_com: float) -> ComReference:
        """WBC reference while walking. Open loop (``mpc_state = 'reference'``): the generator's prediction at
        t_k + delta. Closed loop: the state at t_k the MPC started from and the LIP acceleration of the mean
        ZMP of [t_k, t_k + delta] (the prediction at t_k + delta compared with the measured state at t_k would
        give the PD a positive CoM velocity feedback, kp delta v)."""
        if not self._closed_loop:
            c, cv, ca = gen.com_xy, gen.com_velocity_xy, gen.com_acceleration_xy
            return ComReference(np.array([c[0], c[1], z_com]), np.array([cv[0], cv[1], 0.0]),
                                np.array([ca[0], ca[1], 0.0]), gen.zmp_xy)
        w = np.zeros(2) if w_hat is None else w_hat
        a2 = self.mpc.eta_now**2 * (start[0] - 0.5 * (start[2] + gen.zmp_xy)) + w
        return ComReference(np.array([start[0][0], start[0][1], z_com]), np.array([start[1][0], start[1][1], 0.0]),
                            np.array([a2[0], a2[1], 0.0]), gen.zmp_xy)

    def _swing(self, t_s: float, plan: FootstepPlan, m: Measurement) -> tuple[float, FootTargets]:
        """Swing: the torso yaw reference (halfway between the support and the next footstep) and the foot
        targets; in single support the swing foot follows :func:`~coop_control.swing.swing_pose` from where it
        lifted off to the next footstep, and the support foot's landing is recorded."""
        gait = self.gait
        feet = FootTargets.standing(m)
        ph = gait_phase(plan, t_s, gait.double_support_s)
        sup = plan.steps[0]
        nxt = plan.steps[1] if len(plan.steps) > 1 else sup
        yaw_ref = mean_yaw(sup.theta, nxt.theta)
        if ph.double_support:
            self._swing_key = None
            return yaw_ref, feet
        k_sw = int(sup.foot.other)
        self._record_landing(sup, m)
        if self._swing_key != sup.t_start_s:
            self._swing_key = sup.t_start_s
            self._swing_start = (m.sole_position_m[k_sw].copy(), float(m.sole_yaw_rad[k_sw]))
        if nxt is not sup:
            start, start_yaw = self._swing_start
            end = np.array([nxt.x, nxt.y, self._ground_z])
            ss = sup.duration_s - gait.double_support_s
            p3, v3, a3, yw = swing_pose(start, start_yaw, end, nxt.theta, ph.phase, ss, gait.swing_height_m)
            feet.contact = (k_sw != 0, k_sw != 1)
            feet.position_m[k_sw] = p3
            feet.rotation[k_sw] = rotation_z(float(yw[0]))
            feet.velocity[k_sw] = np.concatenate([v3, [0.0, 0.0, yw[1]]])
            feet.acceleration[k_sw] = np.concatenate([a3, [0.0, 0.0, yw[2]]])
        return yaw_ref, feet

    def _record_landing(self, support: Footstep, m: Measurement) -> None:
        """The first single-support tick of a support foot (it has settled): record it with its measured sole."""
        if self._landed_key == support.t_start_s:
            return
        self._landed_key = support.t_start_s
        k_sup = int(support.foot)
        self.landings.append(Landing(support, m.sole_position_m[k_sup, :2].copy(), float(m.sole_yaw_rad[k_sup])))

    def _hand_targets(self, ref: ComReference, hand_targets_world: np.ndarray | None,
                      hand_velocities_world: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Hand targets: those given, or (``hands_follow_body``) the standing hand offsets carried with the CoM
        reference and turned by its yaw."""
        if hand_targets_world is None and self.p.hands_follow_body:
            R_yaw = rotation_z(ref.yaw_rad)
            hand_targets_world = ref.position_m * np.array([1.0, 1.0, 0.0]) + self._hand_offset0 @ R_yaw.T
            hand_velocities_world = np.tile(ref.velocity_mps * np.array([1.0, 1.0, 0.0]), (2, 1))
        return hand_targets_world, hand_velocities_world

    def _solve_wbc(self, q: np.ndarray, v: np.ndarray, ref: ComReference, feet: FootTargets,
                   hand_targets_world: np.ndarray | None, hand_velocities_world: np.ndarray | None,
                   hand_forces_world: np.ndarray | None) -> JointCommand:
        """WBC solve: the whole-body QP at the measured state with this tick's references."""
        targets = WbcTargets(
            com_position_m=ref.position_m, com_velocity_mps=ref.velocity_mps,
            com_acceleration_mps2=ref.acceleration_mps2, contact=feet.contact, foot_position_m=feet.position_m,
            foot_rotation=feet.rotation, foot_velocity=feet.velocity, foot_acceleration=feet.acceleration,
            torso_rotation=rotation_z(ref.yaw_rad), hand_position_m=hand_targets_world,
            hand_velocity_mps=hand_velocities_world, hand_forces_world_n=hand_forces_world, posture_q=self._posture_q,
        )
        return self.wbc.solve(q, v, targets)
