"""First-order low-pass filter for the wrist forces (paper Sect. VII, footnote 3: cutoff 3.18 Hz).

Continuous model ``tau y' = x - y`` with ``tau = 1 / (2 pi f_c)``, discretised exactly for an input
held constant over each period (zero-order hold): ``y[k+1] = a y[k] + (1 - a) x[k]``, ``a = exp(-dt / tau)``.
Works on scalars and on arrays of any fixed shape (e.g. a 3D force, or a (2, 3) pair of hand forces).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.constants import CONTROL_PERIOD_S
from coop_control.params import Params, require_positive


@dataclasses.dataclass(frozen=True)
class LowPassParams(Params):
    """Force filter parameters (paper default cutoff 3.18 Hz)."""

    cutoff_hz: float = 3.18

    def validate(self) -> None:
        require_positive(self, 'cutoff_hz')


class LowPassFilter:
    """Exact ZOH discretisation of a first-order low-pass; DC gain 1.

    The first :meth:`update` after construction or :meth:`reset` without a value initialises the
    state to that sample (no start-up transient from zero); ``reset(x)`` sets the state explicitly.
    """

    def __init__(self, cutoff_hz: float = 3.18, timestep_s: float = CONTROL_PERIOD_S,
                 shape: int | tuple[int, ...] = ()):
        if not (cutoff_hz > 0 and math.isfinite(cutoff_hz)):
            raise ValueError(f'cutoff_hz must be positive, got {cutoff_hz!r}')
        if not (timestep_s > 0 and math.isfinite(timestep_s)):
            raise ValueError(f'timestep_s must be positive, got {timestep_s!r}')
        self.cutoff_hz = float(cutoff_hz)
        self.timestep_s = float(timestep_s)
        self.shape: tuple[int, ...] = (shape,) if isinstance(shape, int) else tuple(shape)
        self.alpha = math.exp(-2.0 * math.pi * self.cutoff_hz * self.timestep_s)   # pole a of the discrete filter
        self._y: np.ndarray | None = None

    @classmethod
    def from_params(cls, params: LowPassParams, timestep_s: float, shape: int | tuple[int, ...] = ()) -> LowPassFilter:
        return cls(params.cutoff_hz, timestep_s, shape)

    @property
    def value(self) -> np.ndarray | None:
        """The current output (None before the first sample)."""
        return None if self._y is None else self._y.copy()

    def update(self, x: np.ndarray | float) -> np.ndarray:
        """Feed one sample, return the filtered value (same shape as the input)."""
        x = np.asarray(x, dtype=float)
        if x.shape != self.shape:
            raise ValueError(f'expected shape {self.shape}, got {x.shape}')
        if self._y is None:
            self._y = x.copy()
        else:
            self._y = self.alpha * self._y + (1.0 - self.alpha) * x
        return self._y.copy()

    def reset(self, x: np.ndarray | float | None = None) -> None:
        """Forget the state; with ``x``, start from it."""
        self._y = None if x is None else np.broadcast_to(np.asarray(x, dtype=float), self.shape).copy()
