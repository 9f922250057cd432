"""Planar and spatial rotation helpers: the one place for yaw angles, rotation matrices and quaternions.

Conventions: angles in radians; quaternions are written with their order in the name (``xyzw`` as in
ROS messages, ``wxyz`` as in MuJoCo and Pinocchio's constructor); matrices rotate body vectors into
the world frame.
"""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(angle_rad: float) -> float:
    """``angle_rad`` wrapped to (-pi, pi]."""
    return math.atan2(math.sin(angle_rad), math.cos(angle_rad))


def mean_yaw(a_rad: float, b_rad: float) -> float:
    """The yaw halfway between ``a_rad`` and ``b_rad`` along the shorter arc."""
    return wrap_angle(a_rad + 0.5 * wrap_angle(b_rad - a_rad))


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors, written out: the same arithmetic as ``np.cross`` at a tenth of its cost (about
    60 us per call there on this machine, a per-tick cost in the contact and load moments)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def rotation_2d(angle_rad: float) -> np.ndarray:
    """2x2 rotation matrix by ``angle_rad``."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s], [s, c]])


def rotation_z(yaw_rad: float) -> np.ndarray:
    """3x3 rotation about the world z axis by ``yaw_rad``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of_matrix(R: np.ndarray) -> float:
    """Yaw (heading of the x axis in the world xy plane) of a 3x3 or 2x2 rotation matrix."""
    return math.atan2(R[1, 0], R[0, 0])


def matrix_from_quat_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    """3x3 rotation matrix of a unit quaternion given as (x, y, z, w)."""
    x, y, z, w = quat_xyzw
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def yaw_of_quat_wxyz(w: float, x: float, y: float, z: float) -> float:
    """Yaw of a unit quaternion given as (w, x, y, z)."""
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
