"""Footsteps and the gait timeline shared by every planner, the MPC, the swing generator and the WBC.

Conventions (used everywhere in coop_control):

* A :class:`FootstepPlan` holds ``steps = (s0, s1, ..., sF)``: ``s0`` is the current support
  foot (already on the ground), ``s1..sF`` the next F footsteps, alternating feet; and
  ``previous``, the support the ZMP comes from at the start of ``s0`` (the previous support
  foot, or the midpoint of both feet when starting from standing).
* Step ``j``'s support phase is ``[t_start_s, t_start_s + duration_s)``; consecutive steps are
  contiguous (``s[j+1].t_start_s == s[j].t_start_s + s[j].duration_s``).
* Each support phase begins with a **double support** of ``double_support_s`` (the moving box
  slides from the previous support, ``previous`` for ``s0`` and ``s[j-1]`` otherwise, to ``s[j]``),
  then **single support** on ``s[j]`` while the other foot swings to ``s[j+1]`` (from ``s[j-1]``,
  or for ``s0`` from wherever that foot lifted off, which the agent measures).
* Replanning keeps the timeline: when ``t`` passes ``s1.t_start_s`` the next plan starts at ``s1``
  with ``previous = s0`` (:func:`shift_plan`); walking starts from :func:`initial_plan`.
* Positions are sole centres in the world frame, ``theta`` the foot yaw (rad).
"""

from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from coop_control.params import ParameterError, Params, require_positive
from coop_control.rotations import rotation_2d


class Foot(enum.IntEnum):
    """Which foot; values match ``coop_msgs/Footstep.LEFT`` / ``RIGHT``."""

    LEFT = 0
    RIGHT = 1

    @property
    def other(self) -> Foot:
        return Foot.RIGHT if self is Foot.LEFT else Foot.LEFT

    @property
    def lateral_sign(self) -> float:
        """+1 for the left foot (on the +y side of the body), -1 for the right."""
        return 1.0 if self is Foot.LEFT else -1.0


@dataclasses.dataclass(frozen=True)
class Footstep:
    """One foot placement: sole centre (m, world), yaw (rad), which foot, and its support phase (s)."""

    x: float
    y: float
    theta: float
    foot: Foot
    t_start_s: float
    duration_s: float

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y])

    @property
    def t_end_s(self) -> float:
        return self.t_start_s + self.duration_s

    def rotation(self) -> np.ndarray:
        """2x2 rotation matrix of the foot yaw."""
        return rotation_2d(self.theta)


@dataclasses.dataclass(frozen=True)
class GaitParams(Params):
    """Timing and stance shared by the planners, the MPC and the swing generator (paper defaults, HRP-4).

    ``step_width_m`` is the paper's ell: the nominal lateral distance between consecutive footsteps.
    """

    step_duration_s: float = 0.6       # T_step
    double_support_s: float = 0.2      # first part of every support phase
    planned_steps: int = 10            # F
    step_width_m: float = 0.2          # ell
    swing_height_m: float = 0.05

    def validate(self) -> None:
        require_positive(self, 'step_duration_s', 'double_support_s', 'planned_steps', 'step_width_m')
        if self.double_support_s >= self.step_duration_s:
            raise ParameterError('double_support_s', 'must be shorter than step_duration_s')
        if self.swing_height_m < 0:
            raise ParameterError('swing_height_m', 'must not be negative')


@dataclasses.dataclass(frozen=True)
class FootstepPlan:
    """The current support foot, the next footsteps and where the ZMP comes from (see module doc)."""

    steps: tuple[Footstep, ...]
    previous: Footstep

    def __post_init__(self) -> None:
        if not self.steps:
            raise ValueError('a footstep plan needs at least the current support foot')

    @property
    def support(self) -> Footstep:
        return self.steps[0]

    def support_before(self, j: int) -> Footstep:
        """The support the moving box leaves at the start of step ``j``."""
        return self.previous if j == 0 else self.steps[j - 1]


@dataclasses.dataclass(frozen=True)
class GaitPhase:
    """Where a time instant falls in a plan."""

    step_index: int          # index j of the support step containing t
    double_support: bool     # True during the first double_support_s of step j
    phase: float             # in [0, 1]: progress through the current DS or SS sub-phase


def gait_phase(plan: FootstepPlan, t_s: float, double_support_s: float) -> GaitPhase:
    """Locate ``t_s`` in ``plan``; times past the end stay in the last step's single support."""
    steps = plan.steps
    j = 0
    while j + 1 < len(steps) and t_s >= steps[j + 1].t_start_s:
        j += 1
    step = steps[j]
    elapsed = t_s - step.t_start_s
    if elapsed < double_support_s:
        return GaitPhase(j, True, max(0.0, elapsed / double_support_s))
    ss_len = max(step.duration_s - double_support_s, 1e-9)
    return GaitPhase(j, False, min(1.0, (elapsed - double_support_s) / ss_len))


def shift_plan(plan: FootstepPlan, t_s: float) -> FootstepPlan:
    """Apply the timeline convention: drop supports that ``t_s`` has left behind."""
    steps, previous = plan.steps, plan.previous
    while len(steps) > 1 and t_s >= steps[1].t_start_s:
        previous, steps = steps[0], steps[1:]
    if steps is plan.steps:
        return plan
    return FootstepPlan(tuple(steps), previous)


def initial_plan(left: Footstep, right: Footstep, t_s: float, gait: GaitParams | None = None,
                 first_support: Foot = Foot.RIGHT) -> FootstepPlan:
    """Start from standing: ``previous`` is the feet midpoint, ``steps[0]`` the first support (from ``t_s``),
    then F steps in place alternating feet (a planner replans them)."""
    gait = GaitParams() if gait is None else gait
    feet = {Foot.LEFT: left, Foot.RIGHT: right}
    yaw_mid = math.atan2(math.sin(left.theta) + math.sin(right.theta), math.cos(left.theta) + math.cos(right.theta))
    t_step = gait.step_duration_s
    mid = Footstep(0.5 * (left.x + right.x), 0.5 * (left.y + right.y), yaw_mid, first_support.other,
                   t_s - t_step, t_step)
    steps = []
    foot = first_support
    for j in range(gait.planned_steps + 1):
        f = feet[foot]
        steps.append(Footstep(f.x, f.y, f.theta, foot, t_s + j * t_step, t_step))
        foot = foot.other
    return FootstepPlan(tuple(steps), mid)


def scripted_walk(gait: GaitParams, duration_s: float, speed_mps: float = 0.1, yaw_rate_radps: float = 0.0,
                  stand_s: float = 1.0) -> list[Footstep]:
    """A fixed footstep sequence (benches and tests): a standing support at the feet midpoint for ``stand_s``,
    then alternating steps at ``speed_mps`` forward, turning at ``yaw_rate_radps``, with ``planned_steps``
    more than ``duration_s`` needs."""
    steps = [Footstep(0.0, 0.0, 0.0, Foot.RIGHT, 0.0, stand_s)]
    t, x, y, yaw, foot = stand_s, 0.0, 0.0, 0.0, Foot.LEFT
    for j in range(int(duration_s / gait.step_duration_s) + gait.planned_steps + 2):
        c, s = math.cos(yaw), math.sin(yaw)
        half = foot.lateral_sign * gait.step_width_m / 2
        steps.append(Footstep(x - s * half, y + c * half, yaw, foot, t, gait.step_duration_s))
        t += gait.step_duration_s
        if j >= 1:
            x += c * speed_mps * gait.step_duration_s
            y += s * speed_mps * gait.step_duration_s
            yaw += yaw_rate_radps * gait.step_duration_s
        foot = foot.other
    return steps


def shift_footsteps(plan: FootstepPlan, shift_xy: np.ndarray) -> FootstepPlan:
    """The plan with every step after the current support moved by ``shift_xy`` (m, world; IS-MPC's footstep
    adaptation)."""
    dx, dy = (float(v) for v in shift_xy)
    moved = tuple(dataclasses.replace(s, x=s.x + dx, y=s.y + dy) for s in plan.steps[1:])
    return FootstepPlan((plan.steps[0], *moved), plan.previous)


def retime_support(plan: FootstepPlan, end_shift_s: float) -> FootstepPlan:
    """The plan with the current support ending ``end_shift_s`` later (earlier when negative): ``steps[1]`` lands
    then, and every later step keeps its length (the timeline stays contiguous)."""
    s0 = plan.steps[0]
    moved = tuple(dataclasses.replace(s, t_start_s=s.t_start_s + end_shift_s) for s in plan.steps[1:])
    return FootstepPlan((dataclasses.replace(s0, duration_s=s0.duration_s + end_shift_s), *moved), plan.previous)
