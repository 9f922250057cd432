"""The leader's task (velocity and lift profiles, the reference path they define) and its own parameter file.

The velocity profile is piecewise constant: rows ``(t_s, vx, vy, yaw_rate)``, the object's twist from
``t_s`` on, expressed in the object's own frame like a ``cmd_vel`` Twist: ``yaw' = yaw_rate``,
``p' = R(yaw) (vx, vy)``. The lift profile, rows ``(t_s, dz_m)``, is the object's height offset, linear
between its points. The leader's own file (:class:`LeaderParams`) holds its task, its stance distance,
the obstacles of its own map and how it paces the task by its follower (``feel``,
:mod:`coop_control.follower_feel`), as the follower's holds its gains and map.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from coop_control.follower_feel import FollowerFeelParams
from coop_control.obstacles import Obstacle
from coop_control.params import ParameterError, Params, require_positive

VelocityRow = tuple[float, float, float, float]
LiftRow = tuple[float, float]


def velocity_at(profile: Sequence[Sequence[float]], t_s: float) -> tuple[float, float, float]:
    """The profile's twist (vx, vy, yaw rate) at ``t_s``; zero before its first row."""
    current = (0.0, 0.0, 0.0)
    for t0, vx, vy, wz in profile:
        if t_s >= t0:
            current = (vx, vy, wz)
        else:
            break
    return current


def reference_pose(profile: Sequence[Sequence[float]], t_s: float) -> np.ndarray:
    """Object pose (x, y, yaw) at ``t_s``: the profile integrated in the moving frame, arcs exactly."""
    return reference_path(profile, [t_s])[0]


def _advance(pose: tuple[float, float, float], twist: Sequence[float], dt: float) -> tuple[float, float, float]:
    """``pose`` moved for ``dt`` by a constant object-frame twist (vx, vy, yaw rate): a straight line or an arc."""
    x, y, yaw = pose
    vx, vy, wz = twist
    if abs(wz) < 1e-12:
        c, s = math.cos(yaw), math.sin(yaw)
        return x + (c * vx - s * vy) * dt, y + (s * vx + c * vy) * dt, yaw
    # integral of R(yaw + wz tau) (vx, vy) over tau in [0, dt]
    y1 = yaw + wz * dt
    sx = (math.sin(y1) - math.sin(yaw)) / wz
    cx = (math.cos(yaw) - math.cos(y1)) / wz
    return x + vx * sx - vy * cx, y + vx * cx + vy * sx, y1


def reference_path(profile: Sequence[Sequence[float]], times_s: Sequence[float]) -> np.ndarray:
    """(n, 3) object poses (x, y, yaw) at the ``times_s`` (any order): the profile integrated exactly, one pass
    over the profile (a recorded command of many rows stays linear in its length)."""
    times = np.asarray(times_s, dtype=float).reshape(-1)
    out = np.zeros((len(times), 3))
    rows = [tuple(float(v) for v in r) for r in profile]
    pose, k, t_pose = (0.0, 0.0, 0.0), -1, 0.0          # pose at t_pose; rows[k] is the twist in force from t_pose
    for i in np.argsort(times, kind='stable'):
        t = float(times[i])
        while k + 1 < len(rows) and rows[k + 1][0] < t:
            t_next = max(rows[k + 1][0], t_pose)
            if k >= 0:
                pose = _advance(pose, rows[k][1:], t_next - t_pose)
            k, t_pose = k + 1, t_next
        if k >= 0 and t > t_pose:
            pose = _advance(pose, rows[k][1:], t - t_pose)
            t_pose = t
        out[i] = pose
    return out


def _require_increasing_times(rows: tuple[tuple[float, ...], ...], name: str) -> None:
    times = [r[0] for r in rows]
    if any(b <= a for a, b in zip(times, times[1:], strict=False)) or (times and times[0] < 0):
        raise ParameterError(name, f'start times must be >= 0 and strictly increasing, got {times}')


@dataclasses.dataclass(frozen=True)
class Task(Params):
    """The leader's task: the object's velocity profile and its lift profile (see the module docstring)."""

    velocity_profile: tuple[VelocityRow, ...] = ((0.0, 0.0, 0.0, 0.0),)
    lift_profile: tuple[LiftRow, ...] = ()

    def validate(self) -> None:
        if not self.velocity_profile:
            raise ParameterError('velocity_profile', 'expected at least one [t, vx, vy, yaw_rate] row')
        _require_increasing_times(self.velocity_profile, 'velocity_profile')
        _require_increasing_times(self.lift_profile, 'lift_profile')

    def velocity_at(self, t_s: float) -> tuple[float, float, float]:
        """Commanded object twist (vx, vy in the object frame, yaw rate) at ``t_s``."""
        return velocity_at(self.velocity_profile, t_s)

    def lift_at(self, t_s: float) -> float:
        """Commanded object height offset (m) at ``t_s``, linear between the profile's points."""
        if not self.lift_profile:
            return 0.0
        return float(np.interp(t_s, [p[0] for p in self.lift_profile], [p[1] for p in self.lift_profile]))

    def reference_pose(self, t_s: float) -> np.ndarray:
        """Reference object pose (x, y, yaw) at ``t_s``: the exact integral of the velocity profile."""
        return reference_pose(self.velocity_profile, t_s)

    def reference_path(self, times_s: Sequence[float]) -> np.ndarray:
        """(n, 3) reference object poses at ``times_s`` (:func:`reference_path`)."""
        return reference_path(self.velocity_profile, times_s)


@dataclasses.dataclass(frozen=True)
class LeaderParams(Params):
    """The leader's own parameter file: its task, its stance centre in the object frame at t = 0 (where the
    world placed it: ``stance_distance_m`` ahead of the object centre, ``stance_lateral_m`` to the object's left),
    the obstacles of its own footstep map, and how it paces the task by what it feels of its follower."""

    stance_distance_m: float
    task: Task = Task()
    obstacles: tuple[Obstacle, ...] = ()
    stance_lateral_m: float = 0.0
    feel: FollowerFeelParams = FollowerFeelParams()

    def validate(self) -> None:
        require_positive(self, 'stance_distance_m')

    @property
    def stance_in_object_xy(self) -> np.ndarray:
        """The stance centre in the object frame at t = 0 (what the leader role carries with the object)."""
        return np.array([self.stance_distance_m, self.stance_lateral_m])
