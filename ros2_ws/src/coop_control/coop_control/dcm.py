"""Fallback CoM generator: divergent-component-of-motion (DCM) tracking on the IS-MPC moving box.

The agent uses it when the IS-MPC reports a failure (``AgentParams.com_generator = 'auto'``) or in its place
(``'dcm'``). It follows the same timeline and moving box (:func:`coop_control.ismpc.moving_box`) and the same
LIP (paper eq. 2, no disturbance), so its output can seed the MPC again on the next tick.
"""

from __future__ import annotations

import math

import numpy as np

from coop_control.footstep import FootstepPlan
from coop_control.ismpc import moving_box
from coop_control.rotations import rotation_2d


class DcmGenerator:
    """DCM tracking on the moving box, one control period per :meth:`step`.

    The reference divergent component ``xi_ref = eta int_t^inf exp(-eta (tau - t)) z_mb(tau) d tau`` is the
    bounded LIP solution for a ZMP on the moving-box centre ``z_mb`` (the IS-MPC stability condition with a
    zero-size box), summed over ``preview_s`` with the tail held on the last sample. The ZMP
    ``z = z_mb + (1 + k / eta) (xi - xi_ref)``, clipped to the box (``half_box_m`` in its own frame), makes
    ``xi`` converge to ``xi_ref`` at the rate ``k`` (``gain``); the LIP is integrated exactly over one period
    with that constant ZMP.
    """

    def __init__(self, eta: float, timestep_s: float, preview_s: float, double_support_s: float,
                 half_box_m: tuple[float, float] = (0.035, 0.035), gain: float = 3.0):
        self.eta, self.dt, self.ds = eta, timestep_s, double_support_s
        self.n = int(round(preview_s / timestep_s))
        decay = math.exp(-eta * timestep_s)
        self.w = decay ** np.arange(self.n) * (1.0 - decay)
        self.w_tail = decay**self.n
        self.half_box = np.asarray(half_box_m)
        self.gain = gain

    def step(self, t_s: float, com_xy: np.ndarray, com_velocity_xy: np.ndarray,
             plan: FootstepPlan) -> tuple[np.ndarray, ...]:
        """(com, com velocity, com acceleration, zmp) at t + delta from the reference state at t."""
        eta, dt = self.eta, self.dt
        z, yaws = moving_box(plan, t_s, self.n + 1, dt, self.ds)
        xi_ref = self.w @ (0.5 * (z[:-1] + z[1:])) + self.w_tail * z[-1]
        xi = com_xy + com_velocity_xy / eta
        zmp = z[0] + (1.0 + self.gain / eta) * (xi - xi_ref)
        R = rotation_2d(yaws[0])
        zmp = z[0] + R @ np.clip(R.T @ (zmp - z[0]), -self.half_box, self.half_box)
        a = 0.5 * (xi - zmp)
        b = 0.5 * (com_xy - zmp - com_velocity_xy / eta)
        e_p, e_m = math.exp(eta * dt), math.exp(-eta * dt)
        com = zmp + a * e_p + b * e_m
        vel = eta * (a * e_p - b * e_m)
        return com, vel, eta**2 * (com - zmp), zmp
