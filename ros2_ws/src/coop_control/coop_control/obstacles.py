"""Static obstacles standing on the floor: the one type shared by the footstep planners, scenarios and the world.

A cylinder (``radius_m``, ``height_m``) or a box (``size_m``, rotated by ``yaw_rad`` about the vertical) at
(x, y). The footstep planners keep out of the circle of radius :attr:`Obstacle.footprint_radius_m` around
(x, y) (plus their margin); an obstacle with zero height exists only in a planner's map, not in a world.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from coop_control.params import ParameterError, Params, require_choice, require_non_negative, require_positive

OBSTACLE_KINDS = ('cylinder', 'box')


@dataclasses.dataclass(frozen=True)
class Obstacle(Params):
    """A cylinder or a box on the floor at (x, y); a box's height is its ``size_m[2]``."""

    x: float
    y: float
    radius_m: float = 0.0
    kind: str = 'cylinder'
    height_m: float = 0.0
    size_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float = 0.0

    def __post_init__(self) -> None:
        if self.kind == 'box' and self.height_m == 0.0:
            object.__setattr__(self, 'height_m', self.size_m[2])
        super().__post_init__()

    def validate(self) -> None:
        require_choice(self, 'kind', OBSTACLE_KINDS)
        require_non_negative(self, 'height_m')
        if self.kind == 'cylinder':
            require_positive(self, 'radius_m')
            if any(self.size_m):
                raise ParameterError('size_m', 'a cylinder has radius_m and height_m, not size_m')
        else:
            require_positive(self, 'size_m')
            if self.radius_m:
                raise ParameterError('radius_m', 'a box has size_m, not radius_m')
            if self.height_m != self.size_m[2]:
                raise ParameterError('height_m', f'a box is size_m[2] = {self.size_m[2]} high, got {self.height_m}')

    @property
    def footprint_radius_m(self) -> float:
        """Radius of the smallest circle about (x, y) that holds the footprint (the planners' circle)."""
        if self.kind == 'cylinder':
            return self.radius_m
        return 0.5 * math.hypot(self.size_m[0], self.size_m[1])


def planner_circles(obstacles: Sequence[Obstacle], margin_m: float) -> np.ndarray:
    """(n, 3) rows ``(x, y, footprint radius + margin_m)``: the circles a footstep planner keeps its steps out of."""
    return np.array([[o.x, o.y, o.footprint_radius_m + margin_m] for o in obstacles]).reshape(-1, 3)
