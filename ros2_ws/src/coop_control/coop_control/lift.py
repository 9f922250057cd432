"""The leader's lift (paper Simulation 4): the carried object raised along a height profile.

The leader raises the rest positions of both its hands by the profile's offset; the follower only feels
the result. The acceleration-level hand task alone sags about 7 cm under the follower's grip, so a PI on
each hand's height error ``e_i`` (admittance ``r_z`` minus the measured hand height, in F) adds to the load
the whole-body QP expects on that hand: ``clip(kp e_i + ki int e_i, +-max_force_n)``, the integral bounded
so that its term alone stays within ``max_force_n``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.params import Params, require_positive


@dataclasses.dataclass(frozen=True)
class LiftParams(Params):
    """Gains of the hand-height PI, per hand."""

    kp_n_per_m: float = 150.0
    ki_n_per_m_s: float = 150.0
    max_force_n: float = 20.0          # bound on the extra load of each hand

    def validate(self) -> None:
        require_positive(self, 'kp_n_per_m', 'ki_n_per_m_s', 'max_force_n')


class LiftController:
    """A height profile ``profile(t_s) -> offset (m)`` (None: no lift) and the PI that makes the arms follow it."""

    def __init__(self, profile: Callable[[float], float] | None = None, params: LiftParams | None = None):
        self.profile = profile
        self.params = params or LiftParams()
        self.offset_m = 0.0                  # the profile's offset at the last tick
        self._integral_ms = np.zeros(2)      # int e dt per hand (m s)

    def offset_at(self, t_s: float) -> float:
        """The profile's height offset at ``t_s`` (m), kept as :attr:`offset_m`."""
        self.offset_m = float(self.profile(t_s))
        return self.offset_m

    def extra_load_n(self, target_z_m: np.ndarray, measured_z_m: np.ndarray) -> np.ndarray:
        """(2,) downward force (N) to add to each hand's expected load, from one control period of the PI."""
        p = self.params
        error = np.asarray(target_z_m, dtype=float) - np.asarray(measured_z_m, dtype=float)
        bound = p.max_force_n / p.ki_n_per_m_s
        self._integral_ms = np.clip(self._integral_ms + error * CONTROL_PERIOD_S, -bound, bound)
        return np.clip(p.kp_n_per_m * error + p.ki_n_per_m_s * self._integral_ms, -p.max_force_n, p.max_force_n)
