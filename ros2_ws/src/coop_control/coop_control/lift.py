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
    acceleration_window_s: float = 0.25   # the profile's acceleration (predicted load change) over this window

    def validate(self) -> None:
        require_positive(self, 'kp_n_per_m', 'ki_n_per_m_s', 'max_force_n', 'acceleration_window_s')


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

    def inertial_force_change_n(self, t_s: float, times_s: np.ndarray, carried_mass_kg: float) -> np.ndarray:
        """How the vertical force of the lifted share ``carried_mass_kg`` on the hands changes from ``t_s`` to
        ``times_s`` (N, negative: more hanging): ``-m (z''(t) - z''(t_s))`` with the profile's acceleration taken
        as a central second difference over :attr:`LiftParams.acceleration_window_s` (a piecewise-linear profile's
        corners spread over that window, as the arms' PI cannot follow a corner at once either)."""
        times = np.asarray(times_s, dtype=float).reshape(-1)
        if self.profile is None or times.size == 0:
            return np.zeros(times.size)
        h = self.params.acceleration_window_s
        # the profile sampled every h / 5 (one call per sample), linear in between
        grid = np.arange(min(t_s, times.min()) - h, max(t_s, times.max()) + 1.5 * h, 0.2 * h)
        z = np.array([self.profile(float(t)) for t in grid])
        at = np.concatenate([[t_s], times])
        acc = (np.interp(at - h, grid, z) - 2.0 * np.interp(at, grid, z) + np.interp(at + h, grid, z)) / h**2
        return -carried_mass_kg * (acc[1:] - acc[0])

    def extra_load_n(self, target_z_m: np.ndarray, measured_z_m: np.ndarray) -> np.ndarray:
        """(2,) downward force (N) to add to each hand's expected load, from one control period of the PI."""
        p = self.params
        error = np.asarray(target_z_m, dtype=float) - np.asarray(measured_z_m, dtype=float)
        bound = p.max_force_n / p.ki_n_per_m_s
        self._integral_ms = np.clip(self._integral_ms + error * CONTROL_PERIOD_S, -bound, bound)
        return np.clip(p.kp_n_per_m * error + p.ki_n_per_m_s * self._integral_ms, -p.max_force_n, p.max_force_n)
