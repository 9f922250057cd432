"""The weighted tasks of the whole-body QP (:mod:`coop_control.wbc`), one small object each, as in ``pink``.

A task regulates one quantity with a desired acceleration ``a`` (PD on its error plus feed-forward, minus the
drift ``Jdot v``) and adds ``w ||J qdd - a||^2`` to the QP cost: ``H += w J^T J``, ``g -= w J^T a`` on the
joint-acceleration block. :meth:`Task.terms` gives ``(J, a)`` for the current state and targets (None when
the task is inactive this tick); the controller assembles the tasks in its own order.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

if TYPE_CHECKING:
    from coop_control.wbc import WbcTargets

WORLD_ALIGNED = pin.LOCAL_WORLD_ALIGNED


@dataclasses.dataclass
class WbcState:
    """What the tasks read of one solve's state: Pinocchio data after the controller's kinematics pass
    (frame placements, velocities and drift accelerations at ``qdd = 0``) and the centroidal quantities."""

    model: pin.Model
    data: pin.Data
    q: np.ndarray
    v: np.ndarray
    com_m: np.ndarray                   # (3,) CoM position
    com_velocity_mps: np.ndarray        # (3,)
    com_jacobian: np.ndarray            # (3, nv)
    com_drift_mps2: np.ndarray          # (3,) CoM acceleration at qdd = 0
    angular_momentum_map: np.ndarray    # (3, nv) angular rows of the centroidal momentum matrix A_g
    angular_momentum_drift: np.ndarray  # (3,) dA_g v, angular rows
    angular_momentum: np.ndarray        # (3,) centroidal angular momentum A_g v

    def frame_jacobian(self, frame_id: int) -> np.ndarray:
        """(6, nv) Jacobian of a frame, linear then angular, in the world-aligned frame at its origin."""
        return pin.getFrameJacobian(self.model, self.data, frame_id, WORLD_ALIGNED)

    def frame_velocity(self, frame_id: int) -> pin.Motion:
        return pin.getFrameVelocity(self.model, self.data, frame_id, WORLD_ALIGNED)

    def frame_drift(self, frame_id: int) -> pin.Motion:
        """Classical acceleration of a frame at ``qdd = 0`` (world-aligned)."""
        return pin.getFrameClassicalAcceleration(self.model, self.data, frame_id, WORLD_ALIGNED)


def rotation_error(R_des: np.ndarray, R: np.ndarray) -> np.ndarray:
    """World-frame rotation error ``log(R_des R^T)``."""
    return pin.log3(R_des @ R.T)


class Task:
    """A weighted least-squares term ``weight ||J qdd - a||^2`` of the QP cost."""

    weight: float

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray] | None:
        """``(J, a)``: the task Jacobian (rows, nv) and its desired acceleration; None when inactive."""
        raise NotImplementedError

    def add_to_cost(self, H: np.ndarray, g: np.ndarray, s: WbcState, targets: WbcTargets) -> None:
        """Add ``weight ||J qdd - a||^2`` to the cost ``1/2 x^T H x + g^T x`` (the leading nv block of x)."""
        out = self.terms(s, targets)
        if out is None:
            return
        J, a = out
        nv = J.shape[1]
        H[:nv, :nv] += self.weight * (J.T @ J)
        g[:nv] -= self.weight * (J.T @ a)


@dataclasses.dataclass
class ComTask(Task):
    """Regulates the CoM position to the IS-MPC reference: ``a = c_ref'' + kp (c_ref - c) + kd (c_ref' - c')``."""

    weight: float
    kp: float
    kd: float

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray]:
        a = (targets.com_acceleration_mps2 + self.kp * (targets.com_position_m - s.com_m)
             + self.kd * (targets.com_velocity_mps - s.com_velocity_mps) - s.com_drift_mps2)
        return s.com_jacobian, a


@dataclasses.dataclass
class AngularMomentumTask(Task):
    """Damps the centroidal angular momentum towards zero: ``L_dot = -kd L``."""

    weight: float
    kd: float

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray]:
        return s.angular_momentum_map, -self.kd * s.angular_momentum - s.angular_momentum_drift


@dataclasses.dataclass
class SwingFootTask(Task):
    """Regulates the pose (position and yaw-pitch-roll) of sole ``foot`` to the swing trajectory while that foot
    is not in contact (a foot in contact is held by the QP's contact equality instead)."""

    foot: int
    frame_id: int
    weight: float
    kp: float
    kd: float

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray] | None:
        k, fid = self.foot, self.frame_id
        if targets.contact[k]:
            return None
        J = s.frame_jacobian(fid)
        oMf = s.data.oMf[fid]
        vel = s.frame_velocity(fid).vector
        drift = s.frame_drift(fid).vector
        err = np.concatenate([targets.foot_position_m[k] - oMf.translation,
                              rotation_error(targets.foot_rotation[k], oMf.rotation)])
        a = targets.foot_acceleration[k] + self.kp * err + self.kd * (targets.foot_velocity[k] - vel) - drift
        return J, a


@dataclasses.dataclass
class OrientationTask(Task):
    """Regulates the orientation of one body (torso or pelvis) to ``targets.torso_rotation``, at rest."""

    frame_id: int
    weight: float
    kp: float
    kd: float

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray]:
        fid = self.frame_id
        J = s.frame_jacobian(fid)[3:]
        wv = s.frame_velocity(fid).angular
        drift = s.frame_drift(fid).angular
        err = rotation_error(targets.torso_rotation, s.data.oMf[fid].rotation)
        return J, self.kp * err - self.kd * wv - drift


@dataclasses.dataclass
class HandPositionTask(Task):
    """Regulates the position of hand ``hand`` to its target (world frame); the position error is saturated at
    ``error_clip_m`` so that an unreachable target cannot pull the CoM. Inactive without hand targets."""

    hand: int
    frame_id: int
    weight: float
    kp: float
    kd: float
    error_clip_m: float

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray] | None:
        if targets.hand_position_m is None:
            return None
        k, fid = self.hand, self.frame_id
        hv = targets.hand_velocity_mps if targets.hand_velocity_mps is not None else np.zeros((2, 3))
        J = s.frame_jacobian(fid)[:3]
        vel = s.frame_velocity(fid).linear
        drift = s.frame_drift(fid).linear
        e = targets.hand_position_m[k] - s.data.oMf[fid].translation
        n_e = float(np.linalg.norm(e))
        if n_e > self.error_clip_m:
            e *= self.error_clip_m / n_e
        return J, self.kp * e + self.kd * (hv[k] - vel) - drift


@dataclasses.dataclass
class PostureTask(Task):
    """Regulates the joint angles to ``targets.posture_q`` (the robot's standing posture when None), at rest.

    Its Jacobian selects the joint rows (``J = [0 I]``), so ``J^T J`` is the identity on them: the cost is added
    on the diagonal directly.
    """

    q_standing: np.ndarray
    weight: float
    kp: float
    kd: float

    def desired_acceleration(self, s: WbcState, targets: WbcTargets) -> np.ndarray:
        """``kp (q_ref - q) - kd q'`` on the joints."""
        q_ref = targets.posture_q if targets.posture_q is not None else self.q_standing
        return self.kp * (q_ref[7:] - s.q[7:]) - self.kd * s.v[6:]

    def terms(self, s: WbcState, targets: WbcTargets) -> tuple[np.ndarray, np.ndarray]:
        return np.eye(s.v.shape[0])[6:], self.desired_acceleration(s, targets)

    def add_to_cost(self, H: np.ndarray, g: np.ndarray, s: WbcState, targets: WbcTargets) -> None:
        nv = s.v.shape[0]
        a = self.desired_acceleration(s, targets)
        idx = np.arange(6, nv)
        H[idx, idx] += self.weight
        g[6:nv] -= self.weight * a
