"""Letting go of the object when it pulls harder than carrying it ever should.

A carrier feels the object only through its wrists. While the partner carries its share, the force on
each hand stays near its rest force f_bar (the weighed share of the weight, Sect. III) plus what the
admittance exchanges to coordinate (up to about 17 N with a 15 kg object), and the two hands' vertical
forces change together (weight sharing). When the partner goes down (a crashed or fallen robot, a human
who drops the object) the object rolls in the hands, one hand pushed up and the other pulled down, while
the falling partner drags the object away, and then the whole force departs from f_bar; holding on would
pull this robot down too. :class:`GraspGuard` watches three signs and latches a release once one has
lasted ``release_after_s``; the role then opens its hands and stands:

- a pull: one hand's force, less the vertical deviation both hands share, this far from its f_bar;
- the shared load: the vertical deviation both hands share (the object got heavier for this robot) beyond
  ``release_load_fraction`` of f_bar: the partner has let go of (nearly) its whole share. A load put on the
  object (6 kg on a 10 kg table: 0.6 of f_bar, 0.8 in the jolt it lands with) is carried on;
- a roll that drags: the hands' vertical deviations ``release_roll_force_n`` apart (the object turns about the
  axis towards the partner) *and* the two hands together pulled ``release_roll_drag_n`` along the line between
  them (across that axis): a partner toppling sideways does both (measured: 5.5-10 N of pull across at the tick
  the roll reaches 12 N, leader crashes at 2.0-4.0 s of a walk). The gait and a push on either robot roll the
  object in place (in the closed loop the roll swings to 11 N at the gait frequency and a survived 40 N push
  raises it to 15 N, with under 4 N of net pull), and a load put on the object rolls it while pulling the
  carriers towards each other (6 kg on a 10 kg table in the closed loop: a 15 N roll, 12 N of pull towards the
  partner, under 4 N across).

The roll is watched only where the hands hold the object apart across it (further apart horizontally than
vertically, :meth:`GraspGuard.set_grasp`): with both hands one above the other on one handle, how the vertical
load divides between them says nothing about the object rolling (it swings by 15 N at the gait frequency on
s3's bar while carrying).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.params import Params, require_non_negative, require_positive


@dataclasses.dataclass(frozen=True)
class GraspGuardParams(Params):
    """When a hand force counts as an abnormal pull."""

    enabled: bool = True
    release_force_n: float = 20.0       # |f_i - f_bar_i| on either hand (filtered, world frame) beyond this
    release_after_s: float = 0.05       # an abnormal pull lasting this long: let go
    release_roll_force_n: float = 12.0  # the two hands' vertical deviations this far apart: the object rolls ...
    release_roll_drag_n: float = 5.0    # ... and the two hands together are pulled this hard along the hands' line
    release_load_fraction: float = 0.9  # the vertical deviation both hands share beyond this fraction of f_bar

    def validate(self) -> None:
        require_positive(self, 'release_force_n', 'release_after_s', 'release_roll_force_n', 'release_load_fraction')
        require_non_negative(self, 'release_roll_drag_n')


class GraspGuard:
    """Latches ``released`` once a hand force has deviated from its rest force for long enough."""

    def __init__(self, params: GraspGuardParams | None = None):
        self.params = params or GraspGuardParams()
        self.released = False
        self._over_since_s: float | None = None
        self.watches_roll = True
        self.hands_axis_local = np.array([0.0, 1.0])   # horizontal unit vector from the right hand to the left, in F

    def set_grasp(self, hand_positions_m: np.ndarray) -> None:
        """The hands' rest positions (2, 3) in the carrier's frame F: the roll is watched where they are further
        apart horizontally than vertically."""
        d = np.asarray(hand_positions_m, dtype=float).reshape(2, 3)
        d = d[0] - d[1]
        apart_m = float(np.hypot(d[0], d[1]))
        self.watches_roll = bool(apart_m > abs(d[2]))
        if apart_m > 0.0:
            self.hands_axis_local = d[:2] / apart_m

    def update(self, t_s: float, hand_forces_world: np.ndarray, rest_forces_world: np.ndarray,
               frame_yaw_rad: float = 0.0) -> bool:
        """One tick (``frame_yaw_rad``: F's yaw in the world); True from the tick the release is decided on (and
        ever after)."""
        if self.released:
            return True
        over = self.abnormal(hand_forces_world, rest_forces_world, frame_yaw_rad)
        if not self.params.enabled or not over:
            self._over_since_s = None
            return False
        if self._over_since_s is None:
            self._over_since_s = t_s
        if t_s - self._over_since_s + 1e-9 >= self.params.release_after_s:
            self.released = True
        return self.released

    def abnormal(self, hand_forces_world: np.ndarray, rest_forces_world: np.ndarray,
                 frame_yaw_rad: float = 0.0) -> bool:
        """Whether these forces show one of the three signs of a partner going down (module docstring)."""
        # in plain floats (two 3-vectors: numpy's per-call cost dominates)
        p = self.params
        (rlx, rly, rlz), (rrx, rry, rrz) = np.asarray(rest_forces_world, dtype=float).reshape(2, 3).tolist()
        (flx, fly, flz), (frx, fry, frz) = np.asarray(hand_forces_world, dtype=float).reshape(2, 3).tolist()
        dlx, dly, dlz, drx, dry, drz = flx - rlx, fly - rly, flz - rlz, frx - rrx, fry - rry, frz - rrz
        shared_z = 0.5 * (dlz + drz)
        pull_l = math.sqrt(dlx * dlx + dly * dly + (dlz - shared_z) ** 2)
        pull_r = math.sqrt(drx * drx + dry * dry + (drz - shared_z) ** 2)
        if max(pull_l, pull_r) > p.release_force_n:
            return True
        rest_z = 0.5 * (rlz + rrz)
        if rest_z < 0.0 and shared_z < p.release_load_fraction * rest_z:
            return True
        if not self.watches_roll:
            return False
        roll = abs(dlz - drz)
        c, s = math.cos(frame_yaw_rad), math.sin(frame_yaw_rad)
        ax, ay = self.hands_axis_local.tolist()
        axis_x, axis_y = c * ax - s * ay, s * ax + c * ay          # the hands' axis in the world
        drag = abs(axis_x * (dlx + drx) + axis_y * (dly + dry))
        return roll > p.release_roll_force_n and drag > p.release_roll_drag_n
