"""The robot's local frame F (paper Sect. IV).

Origin at the midpoint of the ground projections of the two feet (the projection exists while a foot
swings; unlike the CoM or the torso, it does not sway with the gait, footnote 1), orientation that of
the current support foot (yaw only). Hand positions ``r_i`` and their references ``r_bar_i`` are
expressed in F; its origin lies on the ground (z = 0).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coop_control.rotations import rotation_2d, rotation_z


@dataclasses.dataclass(frozen=True)
class LocalFrame:
    """Frame F: ``origin_xy`` (m, world, on the ground) and ``yaw`` (rad)."""

    origin_xy: np.ndarray
    yaw: float

    def __post_init__(self) -> None:
        object.__setattr__(self, 'origin_xy', np.asarray(self.origin_xy, dtype=float).reshape(2).copy())
        object.__setattr__(self, 'yaw', float(self.yaw))
        # R_F and the 3D origin, made once (the frame is immutable and used several times a tick)
        object.__setattr__(self, '_rotation3', rotation_z(self.yaw))
        object.__setattr__(self, '_origin3', np.array([self.origin_xy[0], self.origin_xy[1], 0.0]))

    @property
    def origin3(self) -> np.ndarray:
        return self._origin3.copy()

    def rotation2(self) -> np.ndarray:
        """R_F restricted to the ground plane (2x2)."""
        return rotation_2d(self.yaw)

    def rotation3(self) -> np.ndarray:
        """R_F (3x3, rotation about z by ``yaw``)."""
        return self._rotation3.copy()

    def to_local(self, p_world3: np.ndarray) -> np.ndarray:
        """Point, world -> F: ``R_F^T (p - o)``. Accepts (3,) or (n, 3)."""
        p = np.asarray(p_world3, dtype=float)
        return (p - self._origin3) @ self._rotation3

    def to_world(self, r_local3: np.ndarray) -> np.ndarray:
        """Point, F -> world: ``o + R_F r``. Accepts (3,) or (n, 3)."""
        r = np.asarray(r_local3, dtype=float)
        return r @ self._rotation3.T + self._origin3

    def vector_to_local(self, v3: np.ndarray) -> np.ndarray:
        """Free vector (force, velocity), world -> F: ``R_F^T v``."""
        return np.asarray(v3, dtype=float) @ self._rotation3

    def vector_to_world(self, v3: np.ndarray) -> np.ndarray:
        """Free vector, F -> world: ``R_F v``."""
        return np.asarray(v3, dtype=float) @ self._rotation3.T

    def point_xy_to_local(self, p_world_xy: np.ndarray) -> np.ndarray:
        """Ground point, world -> F (2D)."""
        return (np.asarray(p_world_xy, dtype=float) - self.origin_xy) @ self.rotation2()

    def point_xy_to_world(self, r_local_xy: np.ndarray) -> np.ndarray:
        """Ground point, F -> world (2D)."""
        return np.asarray(r_local_xy, dtype=float) @ self.rotation2().T + self.origin_xy


def local_frame(left_xy: np.ndarray, right_xy: np.ndarray, support_yaw: float) -> LocalFrame:
    """F from the feet's ground projections (sole centres, world) and the support foot's yaw."""
    left = np.asarray(left_xy, dtype=float)[:2]
    right = np.asarray(right_xy, dtype=float)[:2]
    return LocalFrame(0.5 * (left + right), support_yaw)
