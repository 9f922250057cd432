"""Letting go of the object when it pulls harder than carrying it ever should.

A carrier feels the object only through its wrists. While the partner carries its share, the force on
each hand stays near its rest force f_bar (the weighed share of the weight, Sect. III) plus what the
admittance exchanges to coordinate (up to about 17 N with a 15 kg object), and the two hands' vertical
forces change together (weight sharing: their difference stays under about 9 N). When the partner goes
down (a crashed or fallen robot, a human who drops the object) the object rolls in the hands, one hand
pushed up and the other pulled down, and then the whole force departs from f_bar; holding on would pull
this robot down too. :class:`GraspGuard` watches both and latches a release once either has lasted
``release_after_s``; the role then opens its hands and stands. The roll is watched only where the hands hold the
object apart across it (further apart horizontally than vertically, :meth:`GraspGuard.set_grasp`): with both hands
one above the other on one handle, how the vertical load divides between them says nothing about the object rolling
(it swings by 15 N at the gait frequency on s3's bar while carrying).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coop_control.params import Params, require_positive


@dataclasses.dataclass(frozen=True)
class GraspGuardParams(Params):
    """When a hand force counts as an abnormal pull."""

    enabled: bool = True
    release_force_n: float = 20.0       # |f_i - f_bar_i| on either hand (filtered, world frame) beyond this
    release_after_s: float = 0.05       # an abnormal pull lasting this long: let go
    release_roll_force_n: float = 12.0  # the two hands' vertical deviations this far apart: the object rolls

    def validate(self) -> None:
        require_positive(self, 'release_force_n', 'release_after_s', 'release_roll_force_n')


class GraspGuard:
    """Latches ``released`` once a hand force has deviated from its rest force for long enough."""

    def __init__(self, params: GraspGuardParams | None = None):
        self.params = params or GraspGuardParams()
        self.released = False
        self._over_since_s: float | None = None
        self.watches_roll = True

    def set_grasp(self, hand_positions_m: np.ndarray) -> None:
        """The hands' rest positions (2, 3), in any frame with z up: the roll is watched where they are further
        apart horizontally than vertically."""
        d = np.asarray(hand_positions_m, dtype=float).reshape(2, 3)
        d = d[0] - d[1]
        self.watches_roll = bool(np.hypot(d[0], d[1]) > abs(d[2]))

    def update(self, t_s: float, hand_forces_world: np.ndarray, rest_forces_world: np.ndarray) -> bool:
        """One tick; True from the tick the release is decided on (and ever after)."""
        if self.released:
            return True
        dev = np.asarray(hand_forces_world) - rest_forces_world
        deviation = float(np.max(np.linalg.norm(dev, axis=1)))
        roll = abs(float(dev[0, 2] - dev[1, 2])) if self.watches_roll else 0.0
        over = deviation > self.params.release_force_n or roll > self.params.release_roll_force_n
        if not self.params.enabled or not over:
            self._over_since_s = None
            return False
        if self._over_since_s is None:
            self._over_since_s = t_s
        if t_s - self._over_since_s + 1e-9 >= self.params.release_after_s:
            self.released = True
        return self.released
