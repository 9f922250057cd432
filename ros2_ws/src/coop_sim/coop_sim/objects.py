"""The carried objects' geometry and where each carrier grasps them, in the object frame. ROS-free, no MuJoCo.

Object frame at t = 0: the world frame, origin at the object's centre, x from the followers' end (back)
to the leader's (front). An object offers grasp *sides*: the edges of a table top (``front`` +x, ``back``
-x, ``left`` +y, ``right`` -y) or the handles of a bar or stretcher (``front`` and ``back``). A carrier's
grasp is a side and ``at``, the position along it (m from the side's middle, positive to the left of a
carrier facing the object); its two hands sit a hand's half separation either side of that point along
the side (both on the point for a bar's vertical handle), and its stance centre is the robot's reach
beyond it, facing the object. The objects' mass is spread over their parts by volume (uniform density),
so their inertia follows from the geometry (:mod:`coop_sim.coop_world` builds them).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.robot_model import ROBOT_SPECS

DEFAULT_HAND_TARGET_M = ROBOT_SPECS['g1'].hand_target_m     # ahead, half lateral separation, height
MIN_STANCE_SPACING_M = 0.40     # two carriers' stance centres at least this far apart (feet clear, arms apart)


@dataclasses.dataclass(frozen=True)
class GraspSide:
    """One edge or handle: its middle (object frame), outward normal and half length along it (m)."""

    middle_xy: tuple[float, float]
    normal_xy: tuple[float, float]
    half_length_m: float

    @property
    def tangent_xy(self) -> np.ndarray:
        """Along the side, to the left of a carrier facing the object (the normal turned by -pi/2)."""
        nx, ny = self.normal_xy
        return np.array([ny, -nx])

    def point(self, at_m: float) -> np.ndarray:
        """The point ``at_m`` along the side from its middle (positive: the left of a carrier facing the object)."""
        return np.asarray(self.middle_xy, dtype=float) + at_m * self.tangent_xy


@dataclasses.dataclass(frozen=True)
class ObjectGeometry:
    """A carried object's shape: length (x) and width (y) of its extent, its grasp sides (edges or handles)."""

    kind: str
    length_m: float
    width_m: float
    grasp_key: str                       # the grasp's key naming a side: 'edge' (a table) or 'handle'
    sides: dict[str, GraspSide]
    vertical_handles: bool = False       # a bar: both hands may hold one vertical handle (object.grasp: one_handle)


def _edges(length_m: float, width_m: float) -> dict[str, GraspSide]:
    hl, hw = 0.5 * length_m, 0.5 * width_m
    return {'front': GraspSide((hl, 0.0), (1.0, 0.0), hw), 'back': GraspSide((-hl, 0.0), (-1.0, 0.0), hw),
            'left': GraspSide((0.0, hw), (0.0, 1.0), hl), 'right': GraspSide((0.0, -hw), (0.0, -1.0), hl)}


STRETCHER_BED_M = (2.0, 0.6)          # the bed (length x width) between the two handle bars
STRETCHER_HANDLE_BAR_M = 0.9          # each end's transverse handle bar (length along y)
STRETCHER_HANDLE_GAP_M = 0.1          # from the bed's end to its handle bar
STRETCHER_LENGTH_M = STRETCHER_BED_M[0] + 2 * STRETCHER_HANDLE_GAP_M

OBJECTS: dict[str, ObjectGeometry] = {
    'table': ObjectGeometry('table', 1.0, 0.6, 'edge', _edges(1.0, 0.6)),
    'long_table': ObjectGeometry('long_table', 2.4, 0.8, 'edge', _edges(2.4, 0.8)),
    'bar': ObjectGeometry('bar', 1.0, 0.05, 'handle',
                          {'front': GraspSide((0.5, 0.0), (1.0, 0.0), 0.1),
                           'back': GraspSide((-0.5, 0.0), (-1.0, 0.0), 0.1)}, vertical_handles=True),
    'stretcher': ObjectGeometry('stretcher', STRETCHER_LENGTH_M, STRETCHER_HANDLE_BAR_M, 'handle',
                                {'front': GraspSide((0.5 * STRETCHER_LENGTH_M, 0.0), (1.0, 0.0),
                                                    0.5 * STRETCHER_HANDLE_BAR_M),
                                 'back': GraspSide((-0.5 * STRETCHER_LENGTH_M, 0.0), (-1.0, 0.0),
                                                   0.5 * STRETCHER_HANDLE_BAR_M)}),
}
OBJECT_KINDS = tuple(OBJECTS)


@dataclasses.dataclass(frozen=True)
class CarrierPlacement:
    """Where one carrier holds the object (object frame): its hands (left, right) and its stance (x, y, yaw)."""

    name: str
    role: str                            # 'leader' or 'follower'
    hands_xy: np.ndarray                 # (2, 2) left then right
    stance_xy: np.ndarray                # (2,) stance centre
    yaw_rad: float                       # facing the object

    @property
    def grasp_xy(self) -> np.ndarray:
        """The middle of the two hands."""
        return self.hands_xy.mean(axis=0)


def carrier_placement(name: str, role: str, geometry: ObjectGeometry, side: str, at_m: float, one_handle: bool,
                      hand_target_m: tuple[float, float, float] = DEFAULT_HAND_TARGET_M) -> CarrierPlacement:
    """The carrier holding ``side`` at ``at_m``: hands a half separation either side of the point (both on it with
    ``one_handle``), the stance centre the robot's reach beyond it along the outward normal, facing the object."""
    s = geometry.sides[side]
    point = s.point(at_m)
    normal = np.asarray(s.normal_xy, dtype=float)
    half = 0.0 if one_handle else hand_target_m[1]
    hands = np.array([point + half * s.tangent_xy, point - half * s.tangent_xy])
    stance = point + hand_target_m[0] * normal
    yaw = math.atan2(-normal[1], -normal[0])
    return CarrierPlacement(name, role, hands, stance, math.pi if yaw <= -math.pi else yaw + 0.0)


def off_object_m(geometry: ObjectGeometry, side: str, at_m: float, one_handle: bool,
                 hand_target_m: tuple[float, float, float] = DEFAULT_HAND_TARGET_M) -> float:
    """How far the outer hand of a grasp at ``at_m`` on ``side`` lies beyond the side's end (<= 0: on the object)."""
    half = 0.0 if one_handle else hand_target_m[1]
    return abs(at_m) + half - geometry.sides[side].half_length_m


def carrier_names(roles: list[str]) -> list[str]:
    """ROS namespaces of the carriers in order: ``leader``; ``follower`` when it is the only one, else
    ``follower_1``, ``follower_2``, ... in list order."""
    followers = sum(1 for r in roles if r == 'follower')
    names, k = [], 0
    for r in roles:
        if r == 'leader':
            names.append('leader')
        else:
            k += 1
            names.append('follower' if followers == 1 else f'follower_{k}')
    return names

