"""Velocities of a run in the carried object's frame, seen through the gait sway (what ``velocity.png`` draws).

A world-frame x velocity mixes forward and lateral motion as soon as the object turns, and the commanded
twist is given in the object frame (``coop_control.task``: ``p' = R(yaw) (vx, vy)``). Here a planar world
velocity is averaged over a window (a chord: the displacement over the window divided by its length, so a
window of one gait cycle, two steps, cancels the lateral sway) and expressed in the object frame at the
window's middle: ``v_obj = R(yaw)^T v_world``. A point carried rigidly with the object at ``r`` (object
frame) is commanded ``(vx, vy) + wz x r = (vx - wz r_y, vy + wz r_x)`` in the same frame.
"""

from __future__ import annotations

import numpy as np

from coop_control.footstep import GaitParams
from coop_control.rotations import rotation_2d

GAIT_CYCLE_S = 2.0 * GaitParams().step_duration_s     # one left and one right step: the lateral sway's period


def window_samples(t_s: np.ndarray, window_s: float) -> int:
    """How many samples of the (uniformly sampled) ``t_s`` one window spans (at least one)."""
    return max(1, int(round(window_s / max(float(np.median(np.diff(t_s))), 1e-9))))


def window_velocity(t_s: np.ndarray, x: np.ndarray, window_s: float = GAIT_CYCLE_S) -> tuple[np.ndarray, np.ndarray]:
    """(window mid times, velocity): the displacement of ``x`` (n, ...) over each sliding window of ``window_s``
    divided by its duration; empty when the run is shorter than one window."""
    t_s, x = np.asarray(t_s, dtype=float), np.asarray(x, dtype=float)
    n = window_samples(t_s, window_s) if len(t_s) > 1 else 1
    if len(t_s) <= n:
        return np.zeros(0), np.zeros((0,) + x.shape[1:])
    dt = (t_s[n:] - t_s[:-n]).reshape((-1,) + (1,) * (x.ndim - 1))
    return 0.5 * (t_s[n:] + t_s[:-n]), (x[n:] - x[:-n]) / dt


def to_object_frame(v_world_xy: np.ndarray, object_yaw_rad: np.ndarray) -> np.ndarray:
    """(n, 2) planar world velocities expressed in the object frame of yaw ``object_yaw_rad`` (n,): R(yaw)^T v."""
    v = np.asarray(v_world_xy, dtype=float).reshape(-1, 2)
    yaw = np.broadcast_to(np.asarray(object_yaw_rad, dtype=float), (len(v),))
    return np.array([rotation_2d(a).T @ vi for a, vi in zip(yaw, v, strict=True)]).reshape(-1, 2)


def object_frame_velocity(t_s: np.ndarray, xy: np.ndarray, object_yaw_rad: np.ndarray,
                          window_s: float = GAIT_CYCLE_S) -> tuple[np.ndarray, np.ndarray]:
    """(window mid times, (m, 2) forward and lateral velocity): the windowed world velocity of the points ``xy``
    (n, 2), in the object frame at the middle of each window (the object's yaw, unwrapped, interpolated there)."""
    t_mid, v_world = window_velocity(t_s, np.asarray(xy, dtype=float)[:, :2], window_s)
    yaw_mid = np.interp(t_mid, t_s, np.unwrap(np.asarray(object_yaw_rad, dtype=float)))
    return t_mid, to_object_frame(v_world, yaw_mid)


def yaw_rate(t_s: np.ndarray, yaw_rad: np.ndarray, window_s: float = GAIT_CYCLE_S) -> tuple[np.ndarray, np.ndarray]:
    """(window mid times, yaw rate rad/s) of a yaw angle series, unwrapped across +-pi."""
    return window_velocity(t_s, np.unwrap(np.asarray(yaw_rad, dtype=float)), window_s)


def carried_point_velocity(commanded_twist: np.ndarray, point_in_object_m: np.ndarray) -> np.ndarray:
    """(n, 2) object-frame velocity commanded to a point fixed at ``point_in_object_m`` in the object by the twists
    ``commanded_twist`` (n, 3: vx, vy, yaw rate): ``(vx - wz r_y, vy + wz r_x)``."""
    c = np.asarray(commanded_twist, dtype=float).reshape(-1, 3)
    rx, ry = np.asarray(point_in_object_m, dtype=float)[:2]
    return np.stack([c[:, 0] - c[:, 2] * ry, c[:, 1] + c[:, 2] * rx], axis=1)


def point_in_object_frame(point_xy: np.ndarray, object_xy: np.ndarray, object_yaw_rad: float) -> np.ndarray:
    """Where the world point ``point_xy`` sits in the object frame of pose (``object_xy``, ``object_yaw_rad``)."""
    return rotation_2d(object_yaw_rad).T @ (np.asarray(point_xy, dtype=float)[:2] - np.asarray(object_xy)[:2])
