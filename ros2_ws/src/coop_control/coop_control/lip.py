"""Perturbed linear inverted pendulum (paper eq. 2) and its dynamically extended, exactly discretised form.

Per horizontal axis: ``x_c'' = eta^2 (x_c - x_z) + w`` with the ZMP velocity ``x_z' = u`` as input, so the
state is ``(x_c, x_c', x_z)``. With ``eta*delta`` the exact zero-order-hold discretisation (input and
disturbance constant over one sample) is, in closed form::

    A = [[ch, sh/eta, 1 - ch], [eta sh, ch, -eta sh], [0, 0, 1]]
    B = [delta - sh/eta, 1 - ch, delta]
    E = [(ch - 1)/eta^2, sh/eta, 0]

with ``ch = cosh(eta delta)``, ``sh = sinh(eta delta)`` (this equals ``expm`` of the continuous system).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.constants import GRAVITY_MPS2
from coop_control.params import ParameterError, Params, require_positive


@dataclasses.dataclass(frozen=True)
class LipParams(Params):
    """Centroidal parameters of the LIP (paper defaults, HRP-4)."""

    mass_kg: float = 38.0
    com_height_m: float = 0.75
    gravity_mps2: float = GRAVITY_MPS2

    def validate(self) -> None:
        require_positive(self, 'mass_kg', 'com_height_m', 'gravity_mps2')


def pendulum_frequency(mass_kg: float, com_height_m: float, vertical_hand_force_n: float,
                       gravity_mps2: float = GRAVITY_MPS2) -> float:
    """eta = sqrt((m g - f_z) / (m z_c)) (1/s), paper eq. (1)-(2): the root of the whole coefficient of
    ``p_c - p_z`` in (1) at constant height (the paper typesets the root over the numerator only).

    ``vertical_hand_force_n`` is the nominal total vertical force the object applies on the hands: negative
    when the object hangs on them, so carrying raises eta.
    """
    if mass_kg <= 0:
        raise ParameterError('mass_kg', f'must be positive, got {mass_kg!r}')
    if com_height_m <= 0:
        raise ParameterError('com_height_m', f'must be positive, got {com_height_m!r}')
    load_n = mass_kg * gravity_mps2 - vertical_hand_force_n
    if not load_n > 0:
        raise ParameterError('vertical_hand_force_n', f'm g - f_z must be positive, got {load_n!r} N')
    return math.sqrt(load_n / (mass_kg * com_height_m))


class ExtendedLip:
    """Exact discretisation at ``timestep_s`` of the extended LIP, state (com, com_vel, zmp), input zmp_vel."""

    def __init__(self, eta: float, timestep_s: float):
        if not (eta > 0 and math.isfinite(eta)):
            raise ParameterError('eta', f'must be positive and finite, got {eta!r}')
        if not (timestep_s > 0 and math.isfinite(timestep_s)):
            raise ParameterError('timestep_s', f'must be positive and finite, got {timestep_s!r}')
        self.eta = float(eta)
        self.timestep_s = float(timestep_s)
        ch, sh = math.cosh(eta * timestep_s), math.sinh(eta * timestep_s)
        self.A = np.array([[ch, sh / eta, 1.0 - ch],
                           [eta * sh, ch, -eta * sh],
                           [0.0, 0.0, 1.0]])
        self.B = np.array([timestep_s - sh / eta, 1.0 - ch, timestep_s])
        self.E = np.array([(ch - 1.0) / eta**2, sh / eta, 0.0])

    def continuous(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous-time (A_c, B_c, E_c) of the extended LIP, eq. (2) with x_z' = u."""
        e2 = self.eta**2
        a_c = np.array([[0.0, 1.0, 0.0], [e2, 0.0, -e2], [0.0, 0.0, 0.0]])
        return a_c, np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])

    def step(self, state3: np.ndarray, u: float | np.ndarray, w: float | np.ndarray) -> np.ndarray:
        """One sample: ``A s + B u + E w``. ``state3`` may be (3,) or (3, n) for n axes (u, w of shape (n,))."""
        s = np.asarray(state3, dtype=float)
        if s.ndim == 1:
            return self.A @ s + self.B * float(u) + self.E * float(w)
        return self.A @ s + np.outer(self.B, u) + np.outer(self.E, w)

    def dcm(self, com: float | np.ndarray, com_velocity: float | np.ndarray) -> float | np.ndarray:
        """Divergent component of motion x_u = x_c + x_c'/eta."""
        return com + com_velocity / self.eta
