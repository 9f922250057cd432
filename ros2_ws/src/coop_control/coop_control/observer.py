"""Disturbance observer for the perturbed LIP (Smaldone et al., Humanoids 2019, arXiv 1907.06029; paper Sect. III).

Per axis, the extended LIP (com x_c, com velocity, zmp x_z; input zmp velocity) of :mod:`coop_control.lip` is
augmented with a constant disturbance ``w' = 0``. The ZMP is measured, so its own state equation is exact and it
enters the remaining part as a known input: between two ticks the ZMP moves linearly from the previous
measurement to the current one (zmp velocity ``(z_k - z_{k-1}) / delta``). The observer state is
``xi = (x_c, x_c', w)`` with the exact discretisation

    xi_k^- = F xi_{k-1} + G (z_{k-1}, u_{k-1}),   xi_k = xi_k^- + L (y_k - H xi_k^-)

(a Luenberger observer in "current estimator" form), ``y`` the measured CoM position (and, optionally, velocity).
``L`` places the eigenvalues of the error dynamics ``(I - L H) F`` at ``exp(-r delta)`` for the configured rates r.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.signal

from coop_control.lip import ExtendedLip
from coop_control.params import ParameterError, Params, require_positive


@dataclasses.dataclass(frozen=True)
class ObserverParams(Params):
    """Observer gains as error-dynamics rates (1/s): eigenvalues exp(-rate delta) of the estimation error.

    ``use_com_velocity``: correct with the measured CoM velocity as well as its position (the agent measures both
    from its joint states and base odometry). Measured with every robot closed on the observer (s1 in process, 30 s;
    with the position only in brackets): ``observer_w_rmse_ratio`` x 0.23 / 0.16 (0.25 / 0.20), planned vs contact
    ZMP 0.013 / 0.013 m (0.018 / 0.017), leader / follower; ``scripts/walk.sh --pattern all --mpc-state observer``:
    slope 0.97 / 0.99, ZMP RMSE 0.0155 m (1.12 / 1.12, 0.0189), the swing foot at WBC weight 100."""

    pole_rates_radps: tuple[float, float, float] = (10.0, 12.0, 14.0)
    use_com_velocity: bool = True       # also correct with the measured CoM velocity (class docstring)

    def validate(self) -> None:
        require_positive(self, 'pole_rates_radps')


def _observer_gain(f: np.ndarray, h: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """L such that eig((I - L h) f) = poles (pole placement on the dual pair (f^T, (h f)^T))."""
    hf = h @ f
    if hf.shape[0] == 1:
        # single output: Ackermann's formula for observers, L = p(f) O^-1 e_n with O the observability matrix
        obs = np.vstack([hf @ np.linalg.matrix_power(f, i) for i in range(f.shape[0])])
        coeffs = np.real(np.poly(poles))
        p_f = sum(c * np.linalg.matrix_power(f, len(coeffs) - 1 - i) for i, c in enumerate(coeffs))
        e_last = np.zeros((f.shape[0], 1))
        e_last[-1, 0] = 1.0
        return p_f @ np.linalg.solve(obs, e_last)
    placed = scipy.signal.place_poles(f.T, hf.T, poles)
    return placed.gain_matrix.T


class DisturbanceObserver:
    """Estimates the constant LIP disturbance w (m/s^2) on x and y from measured CoM (and velocity) and ZMP."""

    def __init__(self, params: ObserverParams, eta: float, timestep_s: float):
        self.params = params
        self._timestep_s = float(timestep_s)
        rows = 2 if params.use_com_velocity else 1
        self._h = np.eye(3)[:rows]
        self._model(eta)
        self.reset()

    def _model(self, eta: float) -> None:
        """F, G and the gain L of the extended LIP at ``eta``."""
        self.lip = ExtendedLip(eta, self._timestep_s)
        a, b, e = self.lip.A, self.lip.B, self.lip.E
        self._f = np.zeros((3, 3))
        self._f[:2, :2] = a[:2, :2]
        self._f[:2, 2] = e[:2]
        self._f[2, 2] = 1.0
        self._g_zmp = a[:2, 2]          # effect of the ZMP at the start of the sample
        self._g_u = b[:2]               # effect of the ZMP velocity over the sample
        poles = np.exp(-np.asarray(self.params.pole_rates_radps, dtype=float) * self._timestep_s)
        try:
            self.gain = _observer_gain(self._f, self._h, poles)        # (3, rows)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise ParameterError('pole_rates_radps', f'cannot place these poles: {exc}') from None
        if not np.all(np.isfinite(self.gain)):
            raise ParameterError('pole_rates_radps', 'observer gain is not finite')

    def set_eta(self, eta: float) -> None:
        """Estimate against the LIP at a new ``eta`` from now on, keeping the estimate: w_hat takes the part of the
        CoM acceleration the old eta explained and the new one does not, eq. (1) at the current estimate,
        ``w_new = w_old + (eta_old^2 - eta_new^2) (x_c - x_z)``, so that the acceleration the pair predicts is
        unchanged at the switch."""
        eta_old = self.lip.eta
        if eta == eta_old:
            return
        self._model(eta)
        if self._xi is not None:
            self._xi[2] += (eta_old**2 - float(eta)**2) * (self._xi[0] - self._zmp)

    def reset(self, w_initial_xy: np.ndarray | None = None) -> None:
        """Forget the estimate; the next update initialises from the measurement with w_hat = ``w_initial_xy``
        (a disturbance known beforehand, e.g. the nominal load; None: zero)."""
        self._xi: np.ndarray | None = None      # (3, 2): rows com, com velocity, w; columns x, y
        self._zmp: np.ndarray | None = None
        self._w_initial = np.zeros(2) if w_initial_xy is None else np.asarray(w_initial_xy, dtype=float).reshape(2)

    @property
    def estimate(self) -> np.ndarray:
        """Current w_hat (2,), m/s^2 (before the first update: the initial estimate given to :meth:`reset`)."""
        return self._w_initial.copy() if self._xi is None else self._xi[2].copy()

    @property
    def state(self) -> np.ndarray | None:
        """Estimated (com, com velocity, w) as a (3, 2) array, or None before the first update."""
        return None if self._xi is None else self._xi.copy()

    def update(self, com_xy: np.ndarray, com_velocity_xy: np.ndarray | None, zmp_xy: np.ndarray) -> np.ndarray:
        """Feed the measurements at t_k; returns w_hat (2,). Non-finite measurements leave the estimate as is."""
        com = np.asarray(com_xy, dtype=float).reshape(2)
        zmp = np.asarray(zmp_xy, dtype=float).reshape(2)
        vel = None if com_velocity_xy is None else np.asarray(com_velocity_xy, dtype=float).reshape(2)
        if not (np.all(np.isfinite(com)) and np.all(np.isfinite(zmp))):
            return self.estimate
        if self.params.use_com_velocity and (vel is None or not np.all(np.isfinite(vel))):
            return self.estimate
        if self._xi is None:
            self._xi = np.zeros((3, 2))
            self._xi[0] = com
            self._xi[2] = self._w_initial
            if vel is not None and np.all(np.isfinite(vel)):
                self._xi[1] = vel
            self._zmp = zmp
            return self.estimate
        u = (zmp - self._zmp) / self._timestep_s
        pred = self._f @ self._xi
        pred[:2] += np.outer(self._g_zmp, self._zmp) + np.outer(self._g_u, u)
        y = com[None, :] if not self.params.use_com_velocity else np.stack([com, vel])
        innovation = y - self._h @ pred
        self._xi = pred + self.gain @ innovation
        self._zmp = zmp
        return self.estimate


def disturbance_offset(w_hat_xy: np.ndarray, eta: float) -> np.ndarray:
    """c_w = w_hat / eta^2 (m), the stability-constraint term for a constant disturbance estimate [13]."""
    return np.asarray(w_hat_xy, dtype=float) / eta**2

