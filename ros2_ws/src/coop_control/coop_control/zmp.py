"""The ZMP of ground reaction wrenches: one definition for the agents' sole force/torque sensors and the simulator's
ground truth.

A ground reaction wrench is a force ``f`` and a moment ``n`` about the world origin (world frame). Its ZMP on the
plane ``z = h`` is the point about which the wrench has no horizontal moment,
``(x, y) = ((h f_x - n_y) / f_z, (h f_y + n_x) / f_z)``; without a normal force there is none (NaN).
"""

from __future__ import annotations

import math

import numpy as np

from coop_control.rotations import cross3

MIN_CONTACT_FORCE_N = 1.0   # below this total normal force there is no ZMP


def zmp_of_wrench(wrench: np.ndarray, ground_z_m: float = 0.0) -> np.ndarray:
    """The ZMP on the plane ``z = ground_z_m`` of a ground reaction wrench (force, moment about the world origin):
    the point about which the wrench has no horizontal moment; NaN without contact."""
    f, n = np.asarray(wrench[:3], dtype=float), np.asarray(wrench[3:], dtype=float)
    if not f[2] >= MIN_CONTACT_FORCE_N:
        return np.full(2, math.nan)
    h = ground_z_m
    return np.array([(h * f[0] - n[1]) / f[2], (h * f[1] + n[0]) / f[2]])


def wrench_about_origin(force_local_n: np.ndarray, torque_local_nm: np.ndarray, rotation: np.ndarray,
                        origin_m: np.ndarray) -> np.ndarray:
    """A wrench measured in a frame (force, torque about the frame's origin, both in the frame) as (force, moment
    about the world origin) in the world frame."""
    f = rotation @ np.asarray(force_local_n, dtype=float)
    return np.concatenate([f, rotation @ np.asarray(torque_local_nm, dtype=float) + cross3(origin_m, f)])


def wrench_in_frame(wrench_world: np.ndarray, rotation: np.ndarray, origin_m: np.ndarray) -> tuple[np.ndarray,
                                                                                                   np.ndarray]:
    """The inverse of :func:`wrench_about_origin`: (force, torque about ``origin_m``) in the frame's axes."""
    f, n = np.asarray(wrench_world[:3], dtype=float), np.asarray(wrench_world[3:], dtype=float)
    return rotation.T @ f, rotation.T @ (n - cross3(origin_m, f))


def sole_zmp_xy(sole_force_n: np.ndarray, sole_torque_nm: np.ndarray, sole_rotations: np.ndarray,
                sole_positions_m: np.ndarray, ground_z_m: float = 0.0) -> np.ndarray:
    """The ZMP of both soles' force/torque readings (rows left, right; each in its sole frame about the sole frame's
    origin), with the soles' poses (world); NaN without contact or with a non-finite reading."""
    total = sum(wrench_about_origin(sole_force_n[k], sole_torque_nm[k], sole_rotations[k], sole_positions_m[k])
                for k in range(len(sole_force_n)))
    if not np.all(np.isfinite(total)):
        return np.full(2, math.nan)
    return zmp_of_wrench(total, ground_z_m)
