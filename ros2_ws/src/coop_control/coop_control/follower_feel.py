"""What the leader feels of its follower through its own wrists, and how it paces its task by it. No ROS.

An extension beyond the paper (its Sect. VIII names it as future work): nothing passes between the robots, so the
leader learns how its follower keeps up only from the force the object applies on its own hands. While the follower
follows, that force stays near the rest force f_bar (Sect. III) plus the small exchange the follower's admittance
needs to be pulled along (a few N, at the gait frequency). When the follower lags, is blocked or has stopped
(crashed: its servos hold), the object holds back against the leader's direction of travel, and that *drag*

    d = -(sum_i (f_i - f_bar_i)_xy) . u,     u: the unit direction the leader's task moves its stance centre (world)

grows as the leader walks on (the follower's admittance spring stretches, or a held robot does not give at all).
:class:`FollowerFeel` low-pass filters d (``drag_cutoff_hz``, below the gait frequency) and returns the pace of the
task, a factor s in [-max_yield_pace, 1] on the task's own time (``dtau/dt = s``,
:class:`coop_control.leader_role.LeaderRole`):

* ``following``: d below ``slow_from_n``: s = 1;
* ``slowing``: d between ``slow_from_n`` and ``stop_at_n``: s falls linearly to 0 (a lagging follower sets the pace);
* ``holding``: d reached ``stop_at_n``: s = 0 (the leader steps in place and holds the object), and s < 0 while d
  exceeds ``hold_at_n`` (it gives way back along its path, at ``max_yield_pace`` at most, so that a blocked follower's
  hands are not left stretched), until d has stayed below ``resume_below_n`` for ``resume_after_s`` (the follower has
  caught up);
* ``resuming``: s climbs back to what d allows at ``max_pace_rate_per_s`` at most (it falls at once).

``stop_at_n`` sits below the leader's grasp guard's ``release_force_n`` (:mod:`coop_control.grasp_guard`): the leader
stops before the pull could grow to a release. What the guard judges (a pull far beyond that, the vertical load of a
follower that let go or fell, the object rolling) it still judges alone: then the leader lets go and stands, and
nothing here acts any more. ``enabled: false`` (the default) keeps s = 1 (the paper's leader): the thresholds are
set for one follower, and with two (n3_long_table) the drag of a normal run reaches 10.8 N, which slows that task.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.filters import LowPassFilter
from coop_control.params import ParameterError, Params, require_non_negative, require_positive

FOLLOWING, SLOWING, HOLDING, RESUMING = 'following', 'slowing', 'holding', 'resuming'
STATES = (FOLLOWING, SLOWING, HOLDING, RESUMING)


@dataclasses.dataclass(frozen=True)
class FollowerFeelParams(Params):
    """When the drag (module doc) slows, stops and resumes the leader's task.

    ``min_speed_mps``: a task moving the stance centre slower than this has no direction of travel (the last one is
    kept). ``arm_after_s``: the pace is left alone over the first seconds of walking, while the follower is pulled into
    its gait (the drag reaches 11 N there in s1 and s2, against at most 6.5 N afterwards in s1 - s4).
    """

    enabled: bool = False
    arm_after_s: float = 2.0
    drag_cutoff_hz: float = 1.0
    slow_from_n: float = 8.0
    stop_at_n: float = 12.0
    resume_below_n: float = 4.0
    hold_at_n: float = 6.0
    max_yield_pace: float = 0.5
    resume_after_s: float = 0.5
    max_pace_rate_per_s: float = 0.5
    min_speed_mps: float = 0.005

    def validate(self) -> None:
        require_positive(self, 'drag_cutoff_hz', 'slow_from_n', 'max_pace_rate_per_s', 'min_speed_mps')
        require_non_negative(self, 'resume_after_s', 'arm_after_s')
        if self.stop_at_n <= self.slow_from_n:
            raise ParameterError('stop_at_n', f'must exceed slow_from_n ({self.slow_from_n}), got {self.stop_at_n}')
        require_non_negative(self, 'max_yield_pace')
        if not self.resume_below_n <= self.hold_at_n < self.stop_at_n:
            raise ParameterError('hold_at_n', f'must lie in [resume_below_n, stop_at_n) = [{self.resume_below_n}, '
                                              f'{self.stop_at_n}), got {self.hold_at_n}')
        if self.resume_below_n >= self.stop_at_n:
            raise ParameterError('resume_below_n', f'must be below stop_at_n ({self.stop_at_n}), '
                                                   f'got {self.resume_below_n}')


def drag_n(hand_forces_world: np.ndarray, rest_forces_world: np.ndarray, direction_xy: np.ndarray) -> float:
    """``d = -(sum_i (f_i - f_bar_i)_xy) . u`` (N): how hard the object holds back against the direction ``u``."""
    dev = np.asarray(hand_forces_world, dtype=float).reshape(-1, 3) - np.asarray(rest_forces_world).reshape(-1, 3)
    return -float(dev[:, :2].sum(axis=0) @ np.asarray(direction_xy, dtype=float)[:2])


class FollowerFeel:
    """The drag filter and the pace of the task (module doc); one :meth:`update` per control tick."""

    def __init__(self, params: FollowerFeelParams | None = None, timestep_s: float = CONTROL_PERIOD_S):
        self.params = params or FollowerFeelParams()
        self.timestep_s = timestep_s
        self._filter = LowPassFilter(self.params.drag_cutoff_hz, timestep_s)
        self.direction_xy: np.ndarray | None = None
        self.velocity_xy = np.zeros(2)  # the task's stance-centre velocity it was last given (world)
        self.drag_n = 0.0            # filtered
        self.pace = 1.0
        self.state = FOLLOWING
        self._relaxed_since_s: float | None = None
        self._last_t: float | None = None
        self._first_t: float | None = None
        self.holds = 0               # times it stopped and held

    def allowed_pace(self, drag: float) -> float:
        """What the drag alone allows: 1 below ``slow_from_n``, 0 at ``stop_at_n``, linear between."""
        p = self.params
        return float(np.clip((p.stop_at_n - drag) / (p.stop_at_n - p.slow_from_n), 0.0, 1.0))

    def yield_pace(self, drag: float) -> float:
        """Holding: 0 at ``hold_at_n`` and below, back along the task (negative) above it, ``-max_yield_pace`` at
        ``stop_at_n`` and beyond: the leader gives way until the pull is down to ``hold_at_n``."""
        p = self.params
        return -p.max_yield_pace * float(np.clip((drag - p.hold_at_n) / (p.stop_at_n - p.hold_at_n), 0.0, 1.0))

    def update(self, t_s: float, hand_forces_world: np.ndarray, rest_forces_world: np.ndarray,
               velocity_xy_world: np.ndarray) -> float:
        """This tick's pace s (module doc), from the filtered hand forces, their rest forces and the velocity the
        task (at full pace) gives the stance centre."""
        p = self.params
        dt = self.timestep_s if self._last_t is None else max(t_s - self._last_t, 0.0)
        self._last_t = t_s
        if self._first_t is None:
            self._first_t = t_s
        v = np.asarray(velocity_xy_world, dtype=float)[:2]
        self.velocity_xy = v.copy()
        speed = float(np.hypot(*v))
        if speed >= p.min_speed_mps:
            self.direction_xy = v / speed
        if self.direction_xy is None:
            return self.pace
        raw = drag_n(hand_forces_world, rest_forces_world, self.direction_xy)
        if not math.isfinite(raw):
            return self.pace
        self.drag_n = float(self._filter.update(raw))      # filtered also when disabled: what it would feel
        if not p.enabled or t_s - self._first_t + 1e-9 < p.arm_after_s:
            return self.pace
        allowed = self.allowed_pace(self.drag_n)
        if self.state != HOLDING and allowed <= 0.0:
            self.state, self._relaxed_since_s = HOLDING, None
            self.holds += 1
        if self.state == HOLDING:
            if self.drag_n < p.resume_below_n:
                if self._relaxed_since_s is None:
                    self._relaxed_since_s = t_s
                if t_s - self._relaxed_since_s + 1e-9 >= p.resume_after_s:
                    self.state = RESUMING
            else:
                self._relaxed_since_s = None
            if self.state == HOLDING:
                self.pace = self.yield_pace(self.drag_n)
                return self.pace
        target = allowed
        self.pace = target if target < self.pace else min(target, self.pace + p.max_pace_rate_per_s * dt)
        self.state = FOLLOWING if self.pace >= 1.0 else RESUMING if self.pace < target else SLOWING
        return self.pace
