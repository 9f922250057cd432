"""Leader footstep planner (paper Sect. V, first paragraph: footsteps from a desired velocity, as in [12]).

A virtual stance centre (the origin of frame F) moves with the commanded velocity; footstep ``j``
sits at ``c_j + R(theta_j) (0, +-ell/2)``, with ``c_j = c_{j-1} + R(omega tau_j) v T_step`` and
``theta_j = theta_{j-1} + omega T_step`` (the world velocity is taken to rotate with the yaw rate over
the horizon: a constant twist in the body frame). Each step is then clipped to the kinematic region
``R(theta_{j-1})^T (p_j - p_{j-1}) in (0, +-ell) +- d_a / 2`` and ``|theta_j - theta_{j-1}| <= max``.
Obstacles of the leader's own map (circles ``||p_j - p_o|| >= rho + margin``, the follower planner's
constraint) push a step that lands inside one radially out to its boundary, within the kinematic region;
the task itself is laid out around them, so this only guards the feet near an obstacle.

Timeline (see ``footstep``): ``steps[0]`` is the current support; when ``t`` passes
``steps[1].t_start_s`` the plan is shifted (``previous = old steps[0]``). ``steps[1]`` stays fixed once
the swing towards it has progressed beyond ``freeze_swing_fraction`` (it is never moved mid-air).

Also here: :func:`rigid_point_velocity` (object twist -> velocity of a point carried with the object)
and the replanning-freeze helpers shared with the follower planner.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, shift_plan
from coop_control.params import ParameterError, Params, require_positive
from coop_control.rotations import rotation_2d, wrap_angle


@dataclasses.dataclass(frozen=True)
class LeaderPlannerParams(Params):
    """Kinematic limits (paper d_a = 0.4 x 0.1 m) and the replanning freeze."""

    step_region_m: tuple[float, float] = (0.4, 0.1)      # d_a: admissible rectangle around (0, +-ell)
    max_step_rotation_rad: float = 0.3                   # |theta_j - theta_{j-1}|
    freeze_swing_fraction: float = 0.3                   # steps[1] fixed once its swing is this far
    obstacle_margin_m: float = 0.12                      # added to every obstacle radius (the follower's margin)
    # the task is slowed down (the whole object twist scaled) where the stance centre would have to move faster
    # than the kinematic region lets the feet follow: at most this fraction of d_a / 2 per step, each axis
    feasible_speed_fraction: float = 0.9

    def validate(self) -> None:
        require_positive(self, 'step_region_m', 'max_step_rotation_rad')
        if not 0.0 < self.feasible_speed_fraction <= 1.0:
            raise ParameterError('feasible_speed_fraction', f'must be in (0, 1], got {self.feasible_speed_fraction!r}')
        if self.obstacle_margin_m < 0:
            raise ParameterError('obstacle_margin_m', f'must not be negative, got {self.obstacle_margin_m!r}')
        if not 0.0 <= self.freeze_swing_fraction <= 1.0:
            raise ParameterError('freeze_swing_fraction', f'must be in [0, 1], got {self.freeze_swing_fraction!r}')


def rigid_point_velocity(object_xy: np.ndarray, object_yaw: float, twist_object: np.ndarray,
                         point_xy: np.ndarray) -> np.ndarray:
    """World velocity ``(vx, vy, yaw_rate)`` of a point rigidly attached to the object.

    ``twist_object = (vx, vy, omega)`` is expressed in the object frame (like a ``cmd_vel``):
    ``v_point = R(yaw) (vx, vy) + omega x (p - p_object)``.
    """
    tw = np.asarray(twist_object, dtype=float)
    lever = np.asarray(point_xy, dtype=float)[:2] - np.asarray(object_xy, dtype=float)[:2]
    v = rotation_2d(object_yaw) @ tw[:2] + tw[2] * np.array([-lever[1], lever[0]])
    return np.array([v[0], v[1], tw[2]])


def feasible_twist_scale(velocity_xy_yaw_world: np.ndarray, heading_rad: float, gait: GaitParams,
                         params: LeaderPlannerParams) -> float:
    """Largest factor in (0, 1] by which a commanded stance-centre velocity ``(vx, vy, yaw_rate)`` (world) must
    be scaled so that one step per ``T_step`` can follow it: ``|v_i| T_step <= fraction * d_a,i / 2`` along and
    across ``heading_rad``, and ``|yaw_rate| T_step <= fraction * max_step_rotation_rad``."""
    v = np.asarray(velocity_xy_yaw_world, dtype=float).reshape(3)
    local = rotation_2d(heading_rad).T @ v[:2]
    t_step, frac = gait.step_duration_s, params.feasible_speed_fraction
    limits = [frac * 0.5 * d / t_step for d in params.step_region_m] + [frac * params.max_step_rotation_rad / t_step]
    needed = [abs(local[0]), abs(local[1]), abs(v[2])]
    return float(min([1.0] + [lim / n for lim, n in zip(limits, needed, strict=True) if n > lim]))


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


def stance_centre(step: Footstep, step_width_m: float) -> np.ndarray:
    """The virtual centre a footstep belongs to: ``p - R(theta) (0, +-ell/2)``."""
    return step.position - rotation_2d(step.theta) @ np.array([0.0, step.foot.lateral_sign * 0.5 * step_width_m])


def clip_step(prev: Footstep, target_xy: np.ndarray, foot: Foot, step_width_m: float,
              step_region_m: tuple[float, float]) -> np.ndarray:
    """Clip ``target_xy`` into the rectangle ``(0, +-ell) +- d_a / 2`` aligned with ``prev``."""
    rot = rotation_2d(prev.theta)
    nominal = np.array([0.0, foot.lateral_sign * step_width_m])
    half = 0.5 * np.asarray(step_region_m)
    local = rot.T @ (np.asarray(target_xy, dtype=float) - prev.position)
    local = nominal + np.clip(local - nominal, -half, half)
    return prev.position + rot @ local


def push_out_of_circles(prev: Footstep, target_xy: np.ndarray, foot: Foot, step_width_m: float,
                        step_region_m: tuple[float, float], circles: np.ndarray, iterations: int = 3) -> np.ndarray:
    """``target_xy`` moved radially out of every circle ``(x, y, R)`` it lies in, then clipped into the
    kinematic region (repeated: a clip can move it back in; what remains inside after that is the closest
    admissible step, the caller's plan then walks around on the next steps)."""
    pos = clip_step(prev, target_xy, foot, step_width_m, step_region_m)
    for _ in range(iterations):
        moved = False
        for cx, cy, radius in circles:
            d = pos - (cx, cy)
            dist = float(np.hypot(*d))
            if dist < radius:
                direction = d / dist if dist > 1e-9 else rotation_2d(prev.theta) @ (0.0, foot.lateral_sign)
                pos = np.array([cx, cy]) + radius * direction
                moved = True
        if not moved:
            break
        pos = clip_step(prev, pos, foot, step_width_m, step_region_m)
    return pos


class LeaderFootstepPlanner:
    """Velocity-driven footstep planner for the leader (module doc). Stateless between calls."""

    def __init__(self, params: LeaderPlannerParams, gait: GaitParams, obstacles=()):
        self.params = params
        self.gait = gait
        self.obstacles = tuple(obstacles)     # coop_control.obstacles.Obstacle: the leader's own map
        self._circles = np.array([[o.x, o.y, o.footprint_radius_m + params.obstacle_margin_m] for o in self.obstacles]
                                 ).reshape(-1, 3)

    def plan(self, t_s: float, current: FootstepPlan, velocity_xy_yaw_world: np.ndarray) -> FootstepPlan:
        """Replan the future steps for the commanded stance-centre velocity ``(vx, vy, yaw_rate)`` (world)."""
        gait, prm = self.gait, self.params
        vel = np.asarray(velocity_xy_yaw_world, dtype=float).reshape(3)
        shifted = shift_plan(current, t_s)
        keep = fixed_prefix(shifted, t_s, gait.double_support_s, prm.freeze_swing_fraction)
        steps = list(shifted.steps[:keep])
        t_step = gait.step_duration_s
        omega_step = float(np.clip(vel[2] * t_step, -prm.max_step_rotation_rad, prm.max_step_rotation_rad))
        last = steps[-1]
        centre = stance_centre(last, gait.step_width_m)
        horizon_yaw = 0.0    # integrated yaw of the commanded twist since now
        for _ in range(gait.planned_steps + 1 - keep):
            foot = last.foot.other
            theta = wrap_angle(last.theta + omega_step)
            centre = centre + rotation_2d(horizon_yaw + 0.5 * vel[2] * t_step) @ vel[:2] * t_step
            horizon_yaw += vel[2] * t_step
            target = centre + rotation_2d(theta) @ np.array([0.0, foot.lateral_sign * 0.5 * gait.step_width_m])
            pos = push_out_of_circles(last, target, foot, gait.step_width_m, prm.step_region_m, self._circles)
            step = Footstep(float(pos[0]), float(pos[1]), theta, foot, last.t_end_s, t_step)
            centre = stance_centre(step, gait.step_width_m)     # clipped steps do not accumulate a lead
            steps.append(step)
            last = step
        return FootstepPlan(tuple(steps), shifted.previous)
