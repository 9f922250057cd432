"""Swing-foot trajectory between two footsteps (used by the WBC during single support).

Horizontal position and yaw follow the quintic ``s(phi) = 10 phi^3 - 15 phi^4 + 6 phi^5`` (zero
velocity and acceleration at lift-off and touch-down); height is the linear-in-s blend of the end
heights plus a bump ``h * 64 phi^3 (1 - phi)^3`` (peak ``h`` at mid-swing, zero velocity and
acceleration at both ends). ``phi`` in [0, 1] is the swing phase (single-support progress, see
``footstep.gait_phase``); derivatives are with respect to time, for a swing lasting ``duration_s``.
"""

from __future__ import annotations

import numpy as np

from coop_control.rotations import wrap_angle


def quintic_blend(phase: float) -> tuple[float, float, float]:
    """``s, ds/dphi, d2s/dphi2`` of the minimum-jerk blend, phase clipped to [0, 1]."""
    p = min(max(phase, 0.0), 1.0)
    s = p**3 * (10.0 - 15.0 * p + 6.0 * p * p)
    ds = 30.0 * p * p * (1.0 - p) ** 2
    dds = 60.0 * p * (1.0 - p) * (1.0 - 2.0 * p)
    return s, ds, dds


def bump(phase: float) -> tuple[float, float, float]:
    """``b = 64 phi^3 (1 - phi)^3`` (peak 1 at 0.5) and its first two phase derivatives."""
    p = min(max(phase, 0.0), 1.0)
    q = 1.0 - p
    b = 64.0 * p**3 * q**3
    db = 192.0 * p * p * q * q * (q - p)
    ddb = 384.0 * p * q * (q * q - 3.0 * p * q + p * p)
    return b, db, ddb


def swing_trajectory(start_xyz: np.ndarray, end_xyz: np.ndarray, phase: float, duration_s: float,
                     height_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Swing-foot sole position, velocity and acceleration (world) at ``phase`` of a ``duration_s`` swing."""
    if not duration_s > 0:
        raise ValueError(f'duration_s must be positive, got {duration_s!r}')
    start = np.asarray(start_xyz, dtype=float).reshape(3)
    end = np.asarray(end_xyz, dtype=float).reshape(3)
    s, ds, dds = quintic_blend(phase)
    b, db, ddb = bump(phase)
    delta = end - start
    up = np.array([0.0, 0.0, height_m])
    pos = start + s * delta + b * up
    vel = (ds * delta + db * up) / duration_s
    acc = (dds * delta + ddb * up) / duration_s**2
    return pos, vel, acc


def swing_yaw(start_yaw: float, end_yaw: float, phase: float, duration_s: float) -> tuple[float, float, float]:
    """Swing-foot yaw, yaw rate and yaw acceleration, along the shortest way (wrapped difference)."""
    if not duration_s > 0:
        raise ValueError(f'duration_s must be positive, got {duration_s!r}')
    delta = wrap_angle(end_yaw - start_yaw)
    s, ds, dds = quintic_blend(phase)
    return wrap_angle(start_yaw + s * delta), ds * delta / duration_s, dds * delta / duration_s**2


def swing_pose(start_xyz: np.ndarray, start_yaw: float, end_xyz: np.ndarray, end_yaw: float, phase: float,
               duration_s: float, height_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Position and yaw together: (pos3, vel3, acc3, (yaw, yaw_rate, yaw_acc))."""
    pos, vel, acc = swing_trajectory(start_xyz, end_xyz, phase, duration_s, height_m)
    yaw = np.array(swing_yaw(start_yaw, end_yaw, phase, duration_s))
    return pos, vel, acc, yaw


