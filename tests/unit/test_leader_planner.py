"""Leader footstep planner: v T_step per step, integrated yaw, kinematic limits, timeline and freeze."""

import math

import numpy as np
import pytest

from coop_control.footstep import Foot, Footstep, GaitParams, initial_plan
from coop_control.leader_planner import (
    LeaderFootstepPlanner,
    LeaderPlannerParams,
    rigid_point_velocity,
)
from coop_control.params import ParameterError
from coop_control.rotations import rotation_2d, wrap_angle
from coop_control.step_limits import StepLimits, swing_progress

GAIT = GaitParams()


def _standing(yaw: float = 0.0, centre=(0.0, 0.0)):
    c = np.asarray(centre, dtype=float)
    off = rotation_2d(yaw) @ np.array([0.0, 0.5 * GAIT.step_width_m])
    left = Footstep(*(c + off), yaw, Foot.LEFT, 0.0, GAIT.step_duration_s)
    right = Footstep(*(c - off), yaw, Foot.RIGHT, 0.0, GAIT.step_duration_s)
    return initial_plan(left, right, 0.0, GAIT)


def _executed_supports(planner, velocity, seconds, yaw=0.0):
    """Replan every 10 ms along the timeline; return every support step that became steps[0]."""
    plan = _standing(yaw)
    supports = [plan.steps[0]]
    for k in range(int(seconds / 0.01)):
        plan = planner.plan(k * 0.01, plan, velocity)
        assert len(plan.steps) == GAIT.planned_steps + 1
        for a, b in zip(plan.steps, plan.steps[1:], strict=False):
            assert b.t_start_s == pytest.approx(a.t_end_s)
            assert b.foot is a.foot.other
        if plan.steps[0] != supports[-1]:
            assert plan.previous == supports[-1]          # timeline: previous = old steps[0]
            supports.append(plan.steps[0])
    return supports


def _check_limits(steps, params):
    for a, b in zip(steps, steps[1:], strict=False):
        local = rotation_2d(a.theta).T @ (b.position - a.position)
        nominal = np.array([0.0, b.foot.lateral_sign * GAIT.step_width_m])
        assert np.all(np.abs(local - nominal) <= 0.5 * np.array(params.limits.step_region_m) + 1e-9)
        assert abs(wrap_angle(b.theta - a.theta)) <= params.limits.max_step_rotation_rad + 1e-9


@pytest.mark.parametrize('yaw, velocity', [(0.0, (0.1, 0.0)), (math.pi, (0.1, 0.0)), (0.4, (0.05, 0.04))])
def test_constant_velocity_gives_v_t_step_per_step(yaw, velocity):
    planner = LeaderFootstepPlanner(LeaderPlannerParams(), GAIT)
    v = np.array([*velocity, 0.0])
    supports = _executed_supports(planner, v, 8.0, yaw)
    assert len(supports) >= 12
    pos = np.array([s.position for s in supports[2:]])
    pos = pos[len(pos) % 2 == 0:]           # odd count: first and last are the same foot
    mean_step = (pos[-1] - pos[0]) / (len(pos) - 1)
    np.testing.assert_allclose(mean_step, v[:2] * GAIT.step_duration_s, atol=2e-3)
    # one plan: the future steps advance by v T_step as well
    plan = planner.plan(0.0, _standing(yaw), v)
    fut = np.array([s.position for s in plan.steps[2:]])
    np.testing.assert_allclose(np.diff(fut[::2], axis=0) / 2, np.tile(v[:2] * GAIT.step_duration_s, (4, 1)),
                               atol=1e-9)


def test_orientations_integrate_yaw_rate():
    planner = LeaderFootstepPlanner(LeaderPlannerParams(), GAIT)
    plan = planner.plan(0.0, _standing(), np.array([0.1, 0.0, 0.2]))
    thetas = np.array([s.theta for s in plan.steps])
    np.testing.assert_allclose(np.diff(thetas), 0.2 * GAIT.step_duration_s, atol=1e-12)
    # the path curves: the velocity rotates with the yaw over the horizon
    assert plan.steps[-1].y > 0.05


def test_excessive_commands_respect_kinematic_limits():
    params = LeaderPlannerParams()
    planner = LeaderFootstepPlanner(params, GAIT)
    for v in ([2.0, 1.0, 3.0], [-2.0, -1.0, -3.0], [0.0, 0.5, 0.0]):
        supports = _executed_supports(planner, np.array(v), 3.0)
        plan = planner.plan(3.0, _standing(), np.array(v))
        _check_limits(plan.steps, params)
        _check_limits(supports, params)


def test_zero_velocity_steps_in_place():
    planner = LeaderFootstepPlanner(LeaderPlannerParams(), GAIT)
    plan = planner.plan(0.0, _standing(), np.zeros(3))
    for s in plan.steps:
        assert s.x == pytest.approx(0.0) and s.y == pytest.approx(s.foot.lateral_sign * 0.1)


def test_swinging_step_is_frozen_past_the_fraction():
    params = LeaderPlannerParams(limits=StepLimits(freeze_swing_fraction=0.3))
    planner = LeaderFootstepPlanner(params, GAIT)
    plan = planner.plan(0.0, _standing(), np.array([0.1, 0.0, 0.0]))
    early = planner.plan(0.25, plan, np.array([0.3, 0.0, 0.0]))       # swing 12 % through: may move
    assert early.steps[1] != plan.steps[1]
    assert swing_progress(plan, 0.4, GAIT.double_support_s) == pytest.approx(0.5)
    late = planner.plan(0.4, plan, np.array([0.3, 0.0, 0.0]))         # 50 % through: frozen
    assert late.steps[1] == plan.steps[1]
    assert late.steps[2] != plan.steps[2]


def test_rigid_point_velocity():
    # object at (1, 0) yawed 90 deg, moving along its x (world +y) and turning at 0.5 rad/s
    v = rigid_point_velocity(np.array([1.0, 0.0]), math.pi / 2, np.array([0.1, 0.0, 0.5]), np.array([0.0, 0.0]))
    np.testing.assert_allclose(v, [0.0, 0.1 - 0.5, 0.5], atol=1e-12)


def test_params():
    with pytest.raises(ParameterError, match=r'^limits\.freeze_swing_fraction'):
        LeaderPlannerParams.from_dict({'limits': {'freeze_swing_fraction': 1.5}})
    with pytest.raises(ParameterError, match=r'^limits\.step_region_m'):
        LeaderPlannerParams.from_dict({'limits': {'step_region_m': [0.4, -0.1]}})


def test_steps_are_pushed_out_of_the_obstacles_of_its_own_map():
    from coop_control.obstacles import Obstacle

    params = LeaderPlannerParams()
    obstacle = Obstacle(0.8, 0.22, 0.05)          # beside the path, over the left foot's line
    keep_out = obstacle.radius_m + params.limits.obstacle_margin_m

    def inside(steps):
        return [s for s in steps if math.hypot(s.x - obstacle.x, s.y - obstacle.y) < keep_out - 1e-9]

    blind = _executed_supports(LeaderFootstepPlanner(params, GAIT), (0.1, 0.0, 0.0), 15.0)
    assert inside(blind)                          # without the map its left foot lands on the obstacle
    mapped = _executed_supports(LeaderFootstepPlanner(params, GAIT, [obstacle]), (0.1, 0.0, 0.0), 15.0)
    assert not inside(mapped)
    _check_limits(mapped, params)
    assert mapped[-1].x == pytest.approx(blind[-1].x, abs=0.05)      # and it still goes where it was told


def test_a_task_faster_than_the_feet_is_scaled_down_to_what_the_steps_can_follow():
    from coop_control.leader_planner import feasible_twist_scale

    params = LeaderPlannerParams()
    lateral_limit = params.feasible_speed_fraction * 0.5 * params.limits.step_region_m[1] / GAIT.step_duration_s
    assert feasible_twist_scale(np.array([0.1, 0.0, 0.05]), 0.0, GAIT, params) == 1.0     # within reach: as is
    # 0.105 m/s sideways (a 0.15 rad/s turn carried 0.7 m from the object centre) for a robot facing +x
    scale = feasible_twist_scale(np.array([0.12, 0.105, 0.15]), 0.0, GAIT, params)
    assert scale == pytest.approx(lateral_limit / 0.105)
    # the same sideways world velocity is forward for a robot facing +y: well within its forward reach
    assert feasible_twist_scale(np.array([0.0, 0.105, 0.15]), math.pi / 2, GAIT, params) == 1.0
    # and the scaled command keeps the steps inside the region, every step
    supports = _executed_supports(LeaderFootstepPlanner(params, GAIT), scale * np.array([0.12, 0.105, 0.0]), 8.0)
    _check_limits(supports, params)
    with pytest.raises(ParameterError, match='feasible_speed_fraction'):
        LeaderPlannerParams(feasible_speed_fraction=0.0)


def test_both_planners_share_one_set_of_step_limits_with_the_papers_kinematic_region():
    from coop_control.follower_planner import FollowerPlannerParams

    assert LeaderPlannerParams().limits == FollowerPlannerParams().limits == StepLimits()
    assert StepLimits().step_region_m == (0.4, 0.1)            # paper Sect. V: d_a = 0.4 x 0.1 m
    limits = StepLimits(step_region_m=(0.3, 0.05), max_step_rotation_rad=0.2)
    planner = LeaderFootstepPlanner(LeaderPlannerParams(limits=limits), GAIT)
    plan = planner.plan(0.0, _standing(), np.array([2.0, 1.0, 3.0]))
    _check_limits(plan.steps, planner.params)
    first = rotation_2d(plan.steps[0].theta).T @ (plan.steps[1].position - plan.steps[0].position)
    assert first[0] == pytest.approx(0.15)                     # at the edge of the narrower region
    assert wrap_angle(plan.steps[1].theta - plan.steps[0].theta) == pytest.approx(0.2)
    with pytest.raises(ParameterError, match=r'^planner\.limits\.obstacle_margin_m'):
        FollowerPlannerParams.from_dict({'limits': {'obstacle_margin_m': -0.1}}, prefix='planner')
