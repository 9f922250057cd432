"""Leader footstep planner (paper Sect. V, first paragraph: footsteps from a desired velocity, as in [12]).

A virtual stance centre (the origin of frame F) moves with the commanded velocity; footstep ``j``
sits at ``c_j + R(theta_j) (0, +-ell/2)``, with ``c_j = c_{j-1} + R(omega tau_j) v T_step`` and
``theta_j = theta_{j-1} + omega T_step`` (the world velocity is taken to rotate with the yaw rate over
the horizon: a constant twist in the body frame). Each step is then clipped to the kinematic region
of :class:`~coop_control.step_limits.StepLimits`. Obstacles of the leader's own map (circles
``||p_j - p_o|| >= rho + margin``, the follower planner's constraint) push a step that lands inside one
radially out to its boundary, within the kinematic region; the task itself is laid out around them, so
this only guards the feet near an obstacle.

Timeline (see ``footstep``): ``steps[0]`` is the current support; when ``t`` passes
``steps[1].t_start_s`` the plan is shifted (``previous = old steps[0]``). ``steps[1]`` stays fixed once
the swing towards it has progressed beyond ``freeze_swing_fraction`` (it is never moved mid-air).

Also here: :func:`rigid_point_velocity` (object twist -> velocity of a point carried with the object)
and :func:`feasible_twist_scale` (the task's slow-down to what the feet can follow).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from coop_control.footstep import Foot, Footstep, FootstepPlan, GaitParams, shift_plan
from coop_control.obstacles import planner_circles
from coop_control.params import ParameterError, Params
from coop_control.rotations import wrap_angle
from coop_control.step_limits import StepLimits, clip_step_xy, fixed_prefix


@dataclasses.dataclass(frozen=True)
class LeaderPlannerParams(Params):
    """The step limits and the task slow-down.

    ``feasible_speed_fraction``: the whole object twist is scaled down where the stance centre would have to move
    faster than this fraction of ``d_a / 2`` per step (each axis), or turn faster than this fraction of the
    rotation limit per step.
    """

    limits: StepLimits = dataclasses.field(default_factory=StepLimits)
    feasible_speed_fraction: float = 0.9

    def validate(self) -> None:
        if not 0.0 < self.feasible_speed_fraction <= 1.0:
            raise ParameterError('feasible_speed_fraction', f'must be in (0, 1], got {self.feasible_speed_fraction!r}')


def rigid_point_velocity(object_xy: np.ndarray, object_yaw: float, twist_object: np.ndarray,
                         point_xy: np.ndarray) -> np.ndarray:
    """World velocity ``(vx, vy, yaw_rate)`` of a point rigidly attached to the object.

    ``twist_object = (vx, vy, omega)`` is expressed in the object frame (like a ``cmd_vel``):
    ``v_point = R(yaw) (vx, vy) + omega x (p - p_object)``.
    """
    vx, vy, omega = np.asarray(twist_object, dtype=float).reshape(3).tolist()      # plain floats: 3 values
    px, py = np.asarray(point_xy, dtype=float)[:2].tolist()
    ox, oy = np.asarray(object_xy, dtype=float)[:2].tolist()
    lever_x, lever_y = px - ox, py - oy
    c, s = math.cos(object_yaw), math.sin(object_yaw)
    return np.array([(c * vx - s * vy) + omega * -lever_y, (s * vx + c * vy) + omega * lever_x, omega])


def feasible_twist_scale(velocity_xy_yaw_world: np.ndarray, heading_rad: float, gait: GaitParams,
                         params: LeaderPlannerParams) -> float:
    """Largest factor in (0, 1] by which a commanded stance-centre velocity ``(vx, vy, yaw_rate)`` (world) must
    be scaled so that one step per ``T_step`` can follow it: ``|v_i| T_step <= fraction * d_a,i / 2`` along and
    across ``heading_rad``, and ``|yaw_rate| T_step <= fraction * max_step_rotation_rad``."""
    vx, vy, yaw_rate = np.asarray(velocity_xy_yaw_world, dtype=float).reshape(3).tolist()
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    local = (c * vx + s * vy, -s * vx + c * vy)                 # R(heading)^T v
    t_step, frac, step = gait.step_duration_s, params.feasible_speed_fraction, params.limits
    limits = [frac * 0.5 * d / t_step for d in step.step_region_m] + [frac * step.max_step_rotation_rad / t_step]
    needed = [abs(local[0]), abs(local[1]), abs(yaw_rate)]
    return float(min([1.0] + [lim / n for lim, n in zip(limits, needed, strict=True) if n > lim]))




def stance_centre(step: Footstep, step_width_m: float) -> np.ndarray:
    """The virtual centre a footstep belongs to: ``p - R(theta) (0, +-ell/2)``."""
    return np.array(_stance_centre_xy(step, step_width_m))


def _stance_centre_xy(step: Footstep, step_width_m: float) -> tuple[float, float]:
    offset = step.foot.lateral_sign * 0.5 * step_width_m
    return step.x + math.sin(step.theta) * offset, step.y - math.cos(step.theta) * offset


def push_out_of_circles(prev: Footstep, target_xy: np.ndarray, foot: Foot, step_width_m: float,
                        step_region_m: tuple[float, float], circles: np.ndarray, iterations: int = 3) -> np.ndarray:
    """``target_xy`` moved radially out of every circle ``(x, y, R)`` it lies in, then clipped into the
    kinematic region (repeated: a clip can move it back in; what remains inside after that is the closest
    admissible step, the caller's plan then walks around on the next steps)."""
    x, y = clip_step_xy(prev, float(target_xy[0]), float(target_xy[1]), foot, step_width_m, step_region_m)
    circle_list = circles.tolist() if isinstance(circles, np.ndarray) else circles
    for _ in range(iterations):
        moved = False
        for cx, cy, radius in circle_list:
            dx, dy = x - cx, y - cy
            dist = math.hypot(dx, dy)
            if dist < radius:
                if dist > 1e-9:
                    ux, uy = dx / dist, dy / dist
                else:       # on the centre: out along the step's lateral direction, R(theta_prev) (0, +-1)
                    ux, uy = -math.sin(prev.theta) * foot.lateral_sign, math.cos(prev.theta) * foot.lateral_sign
                x, y = cx + radius * ux, cy + radius * uy
                moved = True
        if not moved:
            break
        x, y = clip_step_xy(prev, x, y, foot, step_width_m, step_region_m)
    return np.array([x, y])


class LeaderFootstepPlanner:
    """Velocity-driven footstep planner for the leader (module doc). Stateless between calls."""

    def __init__(self, params: LeaderPlannerParams, gait: GaitParams, obstacles=()):
        self.params = params
        self.gait = gait
        self.obstacles = tuple(obstacles)     # coop_control.obstacles.Obstacle: the leader's own map
        self._circles = planner_circles(self.obstacles, params.limits.obstacle_margin_m)
        self._circles_list = self._circles.tolist()      # (x, y, R) rows as floats, for the per-step loop

    def plan(self, t_s: float, current: FootstepPlan, velocity_xy_yaw_world: np.ndarray) -> FootstepPlan:
        """Replan the future steps for the commanded stance-centre velocity ``(vx, vy, yaw_rate)`` (world)."""
        gait, lim = self.gait, self.params.limits
        vx, vy, yaw_rate = np.asarray(velocity_xy_yaw_world, dtype=float).reshape(3).tolist()
        shifted = shift_plan(current, t_s)
        keep = fixed_prefix(shifted, t_s, gait.double_support_s, lim.freeze_swing_fraction)
        steps = list(shifted.steps[:keep])
        t_step, width = gait.step_duration_s, gait.step_width_m
        omega_step = min(max(yaw_rate * t_step, -lim.max_step_rotation_rad), lim.max_step_rotation_rad)
        last = steps[-1]
        cx, cy = _stance_centre_xy(last, width)
        horizon_yaw = 0.0    # integrated yaw of the commanded twist since now
        for _ in range(gait.planned_steps + 1 - keep):
            foot = last.foot.other
            theta = wrap_angle(last.theta + omega_step)
            heading = horizon_yaw + 0.5 * yaw_rate * t_step        # c += R(heading) v T_step
            c, s = math.cos(heading), math.sin(heading)
            cx, cy = cx + (c * vx - s * vy) * t_step, cy + (s * vx + c * vy) * t_step
            horizon_yaw += yaw_rate * t_step
            offset = foot.lateral_sign * 0.5 * width                # target = c + R(theta) (0, +-ell/2)
            target = (cx - math.sin(theta) * offset, cy + math.cos(theta) * offset)
            if self._circles_list:
                x, y = push_out_of_circles(last, target, foot, width, lim.step_region_m, self._circles_list).tolist()
            else:
                x, y = clip_step_xy(last, target[0], target[1], foot, width, lim.step_region_m)
            step = Footstep(x, y, theta, foot, last.t_end_s, t_step)
            cx, cy = _stance_centre_xy(step, width)     # clipped steps do not accumulate a lead
            steps.append(step)
            last = step
        return FootstepPlan(tuple(steps), shifted.previous)
