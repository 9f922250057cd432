"""Hand admittance controller (paper Sect. IV).

Per hand ``i``, in the local frame F:  ``M r'' + C r' + K (r - r_bar) = R_F^T (f - f_bar)``  with
diagonal M, C, K, ``f`` the force the object applies on the hand (world frame), and the rest force
``f_bar = (0, 0, f_bar_z / 2)``, where ``f_bar_z`` is the nominal vertical force on both hands of
this robot (half the object's weight, negative: the object hangs on the hands), i.e. a quarter of
the object's weight per hand.

Each axis is a mass-spring-damper discretised **exactly** for a force held over the period
(zero-order hold, matrix exponential): stable for any positive M, C, K and any timestep. A safety
bound clamps the displacement ``r - r_bar`` to ``+-max_displacement_m`` per axis and zeroes the
velocity component pushing further out.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from coop_control.constants import GRAVITY_MPS2
from coop_control.local_frame import LocalFrame
from coop_control.params import Params, require_non_negative, require_positive

Vec3 = tuple[float, float, float]


@dataclasses.dataclass(frozen=True)
class AdmittanceParams(Params):
    """Diagonal M (kg), C (N s/m), K (N/m) per axis of F, and the displacement bound (m per axis).

    Defaults: the paper's follower (K = 20, 20, 100; C = 50, 50, 150; M = 5, 5, 5).
    """

    mass_kg: Vec3 = (5.0, 5.0, 5.0)
    damping_nspm: Vec3 = (50.0, 50.0, 150.0)
    stiffness_npm: Vec3 = (20.0, 20.0, 100.0)
    max_displacement_m: Vec3 = (0.15, 0.15, 0.15)

    def validate(self) -> None:
        require_positive(self, 'mass_kg', 'max_displacement_m')
        require_non_negative(self, 'damping_nspm', 'stiffness_npm')


# paper Sect. VII: M, C^F, K^F of the follower; M, C^L, K^L of the leader
FOLLOWER_ADMITTANCE = AdmittanceParams()
LEADER_ADMITTANCE = AdmittanceParams(damping_nspm=(200.0, 200.0, 200.0), stiffness_npm=(500.0, 500.0, 500.0))


def nominal_vertical_force(object_mass_kg: float, gravity_mps2: float = GRAVITY_MPS2) -> float:
    """``f_bar_z`` of one robot: half the object's weight, pointing down (N, negative)."""
    return -0.5 * object_mass_kg * gravity_mps2


def zoh_matrices(mass_kg: float, damping_nspm: float, stiffness_npm: float,
                 timestep_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of ``m e'' + c e' + k e = u``, state (e, e'): returns (A_d 2x2, B_d 2)."""
    a = np.array([[0.0, 1.0], [-stiffness_npm / mass_kg, -damping_nspm / mass_kg]])
    b = np.array([0.0, 1.0 / mass_kg])
    aug = np.zeros((3, 3))
    aug[:2, :2] = a
    aug[:2, 2] = b
    phi = scipy.linalg.expm(aug * timestep_s)
    return phi[:2, :2].copy(), phi[:2, 2].copy()


class HandAdmittance:
    """One hand's admittance, state ``r`` and ``r_dot`` in F (see module doc).

    ``nominal_vertical_force_n`` is ``f_bar_z`` (both hands of this robot, negative when carrying);
    the per-hand rest force is ``(0, 0, f_bar_z / 2)`` unless :meth:`step` is given one.
    """

    def __init__(self, params: AdmittanceParams, timestep_s: float, r_ref_local3: np.ndarray,
                 nominal_vertical_force_n: float = 0.0):
        if not timestep_s > 0:
            raise ValueError(f'timestep_s must be positive, got {timestep_s!r}')
        self.params = params
        self.timestep_s = float(timestep_s)
        self.f_ref_world3 = np.array([0.0, 0.0, 0.5 * nominal_vertical_force_n])
        self._m = np.array(params.mass_kg)
        self._c = np.array(params.damping_nspm)
        self._k = np.array(params.stiffness_npm)
        self._bound = np.array(params.max_displacement_m)
        mats = [zoh_matrices(m, c, k, self.timestep_s) for m, c, k in zip(self._m, self._c, self._k, strict=True)]
        self.a_d = np.stack([m[0] for m in mats])      # (3, 2, 2) per axis
        self.b_d = np.stack([m[1] for m in mats])      # (3, 2)
        # per axis as floats for :meth:`step`: (a00, a01, a10, a11, b0, b1, bound, c, k, m)
        self._axes = [tuple(float(x) for x in (a[0, 0], a[0, 1], a[1, 0], a[1, 1], b[0], b[1], bound, c, k, m))
                      for a, b, bound, c, k, m in zip(self.a_d, self.b_d, self._bound, self._c, self._k, self._m,
                                                      strict=True)]
        self.r_ref = np.asarray(r_ref_local3, dtype=float).reshape(3).copy()
        self.clamped = np.zeros(3, dtype=bool)
        self.reset()

    def reset(self, r_local3: np.ndarray | None = None) -> None:
        """Back to rest at ``r_ref`` (or at ``r_local3``), zero velocity."""
        self.r = self.r_ref.copy() if r_local3 is None else np.asarray(r_local3, dtype=float).reshape(3).copy()
        self.r_dot = np.zeros(3)
        self.r_ddot = np.zeros(3)
        self.clamped[:] = False

    def set_reference(self, r_ref_local3: np.ndarray) -> None:
        """Move the rest position (e.g. a lift profile); the hand state is kept and converges to it."""
        self.r_ref = np.asarray(r_ref_local3, dtype=float).reshape(3).copy()

    def step(self, force_world3: np.ndarray, frame: LocalFrame,
             f_ref_world3: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Advance one period with the measured (filtered) hand force; returns copies of (r, r_dot) in F."""
        f_ref = self.f_ref_world3 if f_ref_world3 is None else np.asarray(f_ref_world3, dtype=float)
        u = frame.vector_to_local(np.asarray(force_world3, dtype=float) - f_ref)    # R_F^T (f - f_bar)
        # the zero-order-hold step per axis in plain floats (3-vectors: numpy's per-call cost dominates)
        r, r_dot, r_ddot, clamped = [], [], [], []
        for (a00, a01, a10, a11, b0, b1, bound, c, k, m), ui, ri, ref, vi in zip(
                self._axes, u.tolist(), self.r.tolist(), self.r_ref.tolist(), self.r_dot.tolist(), strict=True):
            e = ri - ref
            e_new = a00 * e + a01 * vi + b0 * ui
            v_new = a10 * e + a11 * vi + b1 * ui
            over = abs(e_new) > bound
            e_new = min(max(e_new, -bound), bound)
            if over and v_new * e_new > 0.0:
                v_new = 0.0
            acc = (ui - c * v_new - k * e_new) / m
            if over and acc * e_new > 0.0:
                acc = 0.0
            r.append(ref + e_new)
            r_dot.append(v_new)
            r_ddot.append(acc)
            clamped.append(over)
        self.clamped = np.array(clamped)
        self.r = np.array(r)
        self.r_dot = np.array(r_dot)
        self.r_ddot = np.array(r_ddot)
        return self.r.copy(), self.r_dot.copy()

    def steady_state_displacement(self, force_world3: np.ndarray, frame: LocalFrame,
                                  f_ref_world3: np.ndarray | None = None) -> np.ndarray:
        """``K^-1 R_F^T (f - f_bar)`` (unbounded), the rest displacement under a constant force."""
        f_ref = self.f_ref_world3 if f_ref_world3 is None else np.asarray(f_ref_world3, dtype=float)
        return frame.vector_to_local(np.asarray(force_world3, dtype=float) - f_ref) / self._k
