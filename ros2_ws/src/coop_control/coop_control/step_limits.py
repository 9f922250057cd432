"""Where a footstep may go and when it may still move: the limits both footstep planners obey (Sect. V).

Step ``j`` lies in the kinematic region of step ``j - 1``: ``R(theta_{j-1})^T (p_j - p_{j-1}) in (0, +-ell) +- d_a / 2``
with ``|theta_j - theta_{j-1}|`` bounded; footstep centres keep ``rho + margin`` from an obstacle's centre. A replan
keeps the current support, and ``steps[1]`` as well once the swing towards it has passed ``freeze_swing_fraction``
(a foot in the air is never moved).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.footstep import Foot, Footstep, FootstepPlan
from coop_control.params import ParameterError, Params, require_non_negative, require_positive


@dataclasses.dataclass(frozen=True)
class StepLimits(Params):
    """Kinematic limits of a footstep (paper d_a = 0.4 x 0.1 m) and the replanning freeze."""

    step_region_m: tuple[float, float] = (0.4, 0.1)   # d_a: admissible rectangle around (0, +-ell)
    max_step_rotation_rad: float = 0.3                # |theta_j - theta_{j-1}|
    obstacle_margin_m: float = 0.12                   # added to every obstacle radius: >= foot half-diagonal (G1 0.097)
    freeze_swing_fraction: float = 0.3                # steps[1] fixed once its swing is this far

    def validate(self) -> None:
        require_positive(self, 'step_region_m', 'max_step_rotation_rad')
        require_non_negative(self, 'obstacle_margin_m')
        if not 0.0 <= self.freeze_swing_fraction <= 1.0:
            raise ParameterError('freeze_swing_fraction', f'must be in [0, 1], got {self.freeze_swing_fraction!r}')


def swing_progress(plan: FootstepPlan, t_s: float, double_support_s: float) -> float:
    """Progress in [0, 1] of the swing towards ``steps[1]`` (0 during the double support)."""
    s0 = plan.steps[0]
    ss = max(s0.duration_s - double_support_s, 1e-9)
    return min(1.0, max(0.0, (t_s - s0.t_start_s - double_support_s) / ss))


def fixed_prefix(plan: FootstepPlan, t_s: float, double_support_s: float, freeze_swing_fraction: float) -> int:
    """How many leading steps a replan must keep: 1 (support) or 2 (support and a step in mid-swing)."""
    if len(plan.steps) > 1 and swing_progress(plan, t_s, double_support_s) > freeze_swing_fraction:
        return 2
    return 1


def clip_step(prev: Footstep, target_xy: np.ndarray, foot: Foot, step_width_m: float,
              step_region_m: tuple[float, float]) -> np.ndarray:
    """Clip ``target_xy`` into the rectangle ``(0, +-ell) +- d_a / 2`` aligned with ``prev``."""
    return np.array(clip_step_xy(prev, float(target_xy[0]), float(target_xy[1]), foot, step_width_m, step_region_m))


def clip_step_xy(prev: Footstep, x: float, y: float, foot: Foot, step_width_m: float,
                 step_region_m: tuple[float, float]) -> tuple[float, float]:
    """:func:`clip_step` of the point ``(x, y)`` in plain floats (the planners call it per step and obstacle)."""
    c, s = math.cos(prev.theta), math.sin(prev.theta)
    dx, dy = x - prev.x, y - prev.y
    local_x, local_y = c * dx + s * dy, -s * dx + c * dy            # R(theta_prev)^T (p - p_prev)
    nominal_y = foot.lateral_sign * step_width_m
    half_x, half_y = 0.5 * step_region_m[0], 0.5 * step_region_m[1]
    local_x = min(max(local_x, -half_x), half_x)
    local_y = nominal_y + min(max(local_y - nominal_y, -half_y), half_y)
    return prev.x + c * local_x - s * local_y, prev.y + s * local_x + c * local_y
