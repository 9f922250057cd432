"""What counts as a fall: the floating base below 70 % of its standing height or tilted more than 45 degrees.

One criterion for the sim's end check (:mod:`coop_sim.episode`) and the teleop's status line, which sees the
base only through the sim's odometry.
"""

from __future__ import annotations

import math

FALL_HEIGHT_FRACTION = 0.7          # of the nominal (standing) base height
FALL_TILT_RAD = math.radians(45.0)  # between the base z axis and the vertical


def has_fallen(base_height_m: float, base_quat_xyzw, nominal_base_height_m: float) -> bool:
    """The base at ``base_height_m`` with orientation ``base_quat_xyzw`` (x, y, z, w) has fallen."""
    x, y, _, _ = base_quat_xyzw
    up_z = 1.0 - 2.0 * (x * x + y * y)     # z component of the base z axis in the world
    return bool(base_height_m < FALL_HEIGHT_FRACTION * nominal_base_height_m or up_z < math.cos(FALL_TILT_RAD))
