"""Perturbed linear inverted pendulum (paper eq. 2) and its dynamically extended, exactly discretised form.

Per horizontal axis: ``x_c'' = eta^2 (x_c - x_z) + w`` with the ZMP velocity ``x_z' = u`` as input, so the
state is ``(x_c, x_c', x_z)``. With ``eta*delta`` the exact zero-order-hold discretisation (input and
disturbance constant over one sample) is, in closed form::

    A = [[ch, sh/eta, 1 - ch], [eta sh, ch, -eta sh], [0, 0, 1]]
    B = [delta - sh/eta, 1 - ch, delta]
    E = [(ch - 1)/eta^2, sh/eta, 0]

with ``ch = cosh(eta delta)``, ``sh = sinh(eta delta)`` (this equals ``expm`` of the continuous system).

Time-varying LIP (an extension beyond the paper, its ref. [20]): with eta piecewise constant, ``eta_i`` over sample
``i``, each sample is the exact discretisation above at its own ``eta_i`` (:func:`time_varying_lip`); the
bounded-solution (stability) condition of that model is :func:`time_varying_stability`.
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


def pendulum_frequency(mass_kg: float, com_height_m: float, vertical_hand_force_n: float | np.ndarray,
                       gravity_mps2: float = GRAVITY_MPS2) -> float | np.ndarray:
    """eta = sqrt((m g - f_z) / (m z_c)) (1/s), paper eq. (1)-(2): the root of the whole coefficient of
    ``p_c - p_z`` in (1) at constant height (the paper typesets the root over the numerator only).

    ``vertical_hand_force_n`` is the nominal total vertical force the object applies on the hands: negative
    when the object hangs on them, so carrying raises eta. An array of forces gives an array of etas.
    """
    if mass_kg <= 0:
        raise ParameterError('mass_kg', f'must be positive, got {mass_kg!r}')
    if com_height_m <= 0:
        raise ParameterError('com_height_m', f'must be positive, got {com_height_m!r}')
    load_n = mass_kg * gravity_mps2 - vertical_hand_force_n
    if not np.all(load_n > 0):
        raise ParameterError('vertical_hand_force_n', f'm g - f_z must be positive, got {load_n!r} N')
    if np.ndim(load_n):     # a force profile: one eta per value
        return np.sqrt(load_n / (mass_kg * com_height_m))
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


def time_varying_lip(etas: np.ndarray, timestep_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A (n, 3, 3), B (n, 3), E (n, 3)): the extended LIP exactly discretised over each sample ``i`` with its own
    ``etas[i]`` (eq. 2 with eta piecewise constant; for a constant eta every sample is :class:`ExtendedLip`'s)."""
    eta = np.asarray(etas, dtype=float).reshape(-1)
    if not (np.all(eta > 0) and np.all(np.isfinite(eta))):
        raise ParameterError('eta', f'must be positive and finite, got {etas!r}')
    if not (timestep_s > 0 and math.isfinite(timestep_s)):
        raise ParameterError('timestep_s', f'must be positive and finite, got {timestep_s!r}')
    ch, sh = np.cosh(eta * timestep_s), np.sinh(eta * timestep_s)
    n = eta.size
    a = np.zeros((n, 3, 3))
    a[:, 0, 0], a[:, 0, 1], a[:, 0, 2] = ch, sh / eta, 1.0 - ch
    a[:, 1, 0], a[:, 1, 1], a[:, 1, 2] = eta * sh, ch, -eta * sh
    a[:, 2, 2] = 1.0
    b = np.stack([timestep_s - sh / eta, 1.0 - ch, np.full(n, timestep_s)], 1)
    e = np.stack([(ch - 1.0) / eta**2, sh / eta, np.zeros(n)], 1)
    return a, b, e


@dataclasses.dataclass(frozen=True)
class TimeVaryingStability:
    """The stability condition of the time-varying LIP on a grid of N samples, per axis::

        x_c + dcm_velocity_gain x_c' + disturbance_gain w = sum_i (left_i z_i + right_i z_{i+1}) + held z_N

    with the ZMP ``z`` piecewise linear on the grid (``left_i``, ``right_i``: the weights of the ends of sample i),
    held at ``z_N`` after it, eta held at ``etas[-1]`` after it, and ``w`` constant. For a constant eta this is the
    IS-MPC's ``x_u = eta int_0^inf e^{-eta s} z(s) ds + w / eta^2`` (``dcm_velocity_gain = 1/eta``)."""

    left: np.ndarray                # (N,)
    right: np.ndarray               # (N,)
    held: float
    dcm_velocity_gain: float        # s: the time-varying DCM is x_c + this x_c'
    disturbance_gain: float         # s^2


def time_varying_stability(etas: np.ndarray, timestep_s: float) -> TimeVaryingStability:
    """The bounded-solution condition of the LIP with ``etas[i]`` over sample i (:class:`TimeVaryingStability`).

    At the grid's end the state must lie on the stable manifold of the constant-eta LIP that follows:
    ``x_N + x_N' / eta_N = z_N - w / eta_N^2``. Its covector ``[1, rho]`` on (x, x') is carried back through each
    sample's exact transition ``s_{i+1} = F_i s_i + g0_i z_i + g1_i z_{i+1} + h_i w`` and renormalised to a unit
    position weight at every sample (``r_i`` the factor taken out), so the weights stay of order one: the
    condition at the start is the terminal one divided by ``prod r_i``.
    """
    a, b, e = time_varying_lip(etas, timestep_s)
    eta = np.asarray(etas, dtype=float).reshape(-1)
    n = eta.size
    f00, f01, f10, f11 = a[:, 0, 0], a[:, 0, 1], a[:, 1, 0], a[:, 1, 1]
    rho = np.empty(n + 1)           # covector [1, rho_i] at the start of sample i (rho_N at the grid's end)
    r = np.empty(n)
    rho_next = 1.0 / float(eta[-1])
    rho[n] = rho_next
    f00l, f01l, f10l, f11l = f00.tolist(), f01.tolist(), f10.tolist(), f11.tolist()
    for i in range(n - 1, -1, -1):
        ri = f00l[i] + rho_next * f10l[i]
        rho_next = (f01l[i] + rho_next * f11l[i]) / ri
        r[i] = ri
        rho[i] = rho_next
    decay = np.exp(-np.cumsum(np.log(r)))       # D_i = 1 / prod_{m<=i} r_m
    g1 = b[:, :2] / timestep_s
    g0 = a[:, :2, 2] - g1
    nu = np.stack([np.ones(n), rho[1:]], 1)      # covector after each sample
    left = -decay * np.einsum('ij,ij->i', nu, g0)
    right = -decay * np.einsum('ij,ij->i', nu, g1)
    w_gain = float(decay @ np.einsum('ij,ij->i', nu, e[:, :2]) + decay[-1] / eta[-1]**2)
    return TimeVaryingStability(left, right, float(decay[-1]), float(rho[0]), w_gain)
