"""Follower planner (Sect. V): transportation axis, PID on the hand displacement, footstep QP with obstacles."""

import math

import numpy as np
import pytest

from coop_control.follower_planner import (
    FollowerFootstepPlanner,
    FollowerPlannerParams,
    HandErrorPid,
    Obstacle,
    transportation_angle,
)
from coop_control.footstep import Foot, Footstep, GaitParams, rotation_2d
from coop_control.leader_planner import initial_plan
from coop_control.local_frame import LocalFrame
from coop_control.params import ParameterError

GAIT = GaitParams()
REF_L = np.array([0.25, 0.2, 0.8])
REF_R = np.array([0.25, -0.2, 0.8])
FRAME = LocalFrame(np.zeros(2), 0.0)


def _standing(yaw: float = 0.0):
    off = rotation_2d(yaw) @ np.array([0.0, 0.1])
    left = Footstep(*off, yaw, Foot.LEFT, 0.0, GAIT.step_duration_s)
    right = Footstep(*(-off), yaw, Foot.RIGHT, 0.0, GAIT.step_duration_s)
    return initial_plan(left, right, 0.0, GAIT)


def _local_steps(plan):
    return [rotation_2d(a.theta).T @ (b.position - a.position) for a, b in zip(plan.steps, plan.steps[1:],
                                                                                strict=False)]


def _check_kinematics(plan, params, rel_rotation=True):
    """R_j^T (p_j - p_{j-1}) within (0, +-ell) +- d_a/2, R_j the orientation of the previous footstep."""
    half = 0.5 * np.array(params.step_region_m)
    for a, b in zip(plan.steps, plan.steps[1:], strict=False):
        local = rotation_2d(a.theta).T @ (b.position - a.position)
        nominal = np.array([0.0, b.foot.lateral_sign * GAIT.step_width_m])
        assert np.all(np.abs(local - nominal) <= half + 1e-6), (local, nominal)


@pytest.mark.parametrize('angle', [-0.6, -0.1, 0.0, 0.3, 1.0])
def test_transportation_angle_rotated_layouts(angle):
    rot = rotation_2d(angle)
    left, right = rot @ REF_L[:2], rot @ REF_R[:2]
    assert transportation_angle(left, right) == pytest.approx(angle, abs=1e-12)
    # the axis passes through F's origin whatever the segment's position: only its direction matters
    shift = np.array([0.1, -0.05])
    assert transportation_angle(left + shift, right + shift) == pytest.approx(angle, abs=1e-12)


def test_transportation_angle_sign_follower_turning_left():
    # the leader turns left (CCW): the left hand is pulled back, the right hand forward
    assert transportation_angle(np.array([0.2, 0.2]), np.array([0.3, -0.2])) > 0


def test_transportation_angle_degenerate_case():
    p = np.array([0.3, 0.1])
    assert transportation_angle(p, p + 1e-3) == pytest.approx(math.atan2(0.1 + 5e-4, 0.3 + 5e-4))
    assert transportation_angle(np.array([0.4, -0.2]), np.array([0.4, -0.2])) == pytest.approx(math.atan2(-0.2, 0.4))


def test_zero_error_steps_in_place_at_ell():
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    plan = planner.update(0.0, _standing(), REF_L, REF_R, REF_L, REF_R, FRAME, 0.01)
    assert len(plan.steps) == GAIT.planned_steps + 1
    for local, step in zip(_local_steps(plan), plan.steps[1:], strict=True):
        np.testing.assert_allclose(local, [0.0, step.foot.lateral_sign * GAIT.step_width_m], atol=1e-12)
    assert planner.last_status == 'closed_form'


def test_pull_forward_steps_forward_and_limits_hold():
    params = FollowerPlannerParams()
    planner = FollowerFootstepPlanner(params, GAIT)
    pulled = np.array([0.08, 0.03, 0.0])               # hands displaced forward-left by the object
    plan = planner.update(0.0, _standing(), REF_L + pulled, REF_R + pulled, REF_L, REF_R, FRAME, 0.01)
    assert planner.hand_error == pytest.approx(pulled[:2])
    assert planner.delta_p[0] > 0 and planner.delta_p[1] > 0
    for local, step in zip(_local_steps(plan), plan.steps[1:], strict=True):
        np.testing.assert_allclose(local, planner.delta_p + [0.0, step.foot.lateral_sign * GAIT.step_width_m],
                                   atol=1e-9)
    big = np.array([0.15, 0.15, 0.0])
    for _ in range(1000):
        plan = planner.update(0.0, _standing(), REF_L + big, REF_R + big, REF_L, REF_R, FRAME, 0.01)
    _check_kinematics(plan, params)
    assert _local_steps(plan)[2][0] == pytest.approx(0.2)             # saturated at d_a,x / 2


def test_orientations_follow_delta_theta():
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    rot = rotation_2d(0.2)
    plan = planner.update(0.0, _standing(0.5), np.r_[rot @ REF_L[:2], 0.8], np.r_[rot @ REF_R[:2], 0.8],
                          REF_L, REF_R, LocalFrame(np.zeros(2), 0.5), 0.01)
    assert planner.delta_theta == pytest.approx(0.2)
    thetas = [s.theta for s in plan.steps]
    assert thetas[0] == pytest.approx(0.5)
    np.testing.assert_allclose(thetas[1:], 0.7)


@pytest.mark.parametrize('obstacle', [Obstacle(0.45, -0.1, 0.06), Obstacle(0.5, 0.1, 0.08)])
def test_obstacle_on_the_path_is_avoided(obstacle):
    """A circle on the nominal path of a foot: every footstep centre keeps rho + margin from it."""
    params = FollowerPlannerParams()
    planner = FollowerFootstepPlanner(params, GAIT, [obstacle])
    pulled = np.array([0.1, 0.0, 0.0])
    plan = None
    for k in range(30):                                  # a few ticks: warm-started re-solves
        plan = planner.update(0.01 * k, _standing() if plan is None else plan,
                              REF_L + pulled, REF_R + pulled, REF_L, REF_R, FRAME, 0.01)
    assert planner.last_used_nlp and planner.last_status.startswith('nlp'), planner.last_status
    assert planner.failures == 0
    rho = obstacle.radius_m + params.obstacle_margin_m
    for s in plan.steps[1:]:
        assert math.hypot(s.x - obstacle.x, s.y - obstacle.y) >= rho - 1e-6
    _check_kinematics(plan, params)
    assert plan.steps[-1].x > obstacle.x + rho           # it went past, not stopped in front
    # without the obstacle the nominal plan would have stepped inside the circle
    free = FollowerFootstepPlanner(params, GAIT)
    free_plan = free.update(0.0, _standing(), REF_L + pulled, REF_R + pulled, REF_L, REF_R, FRAME, 0.01)
    for _ in range(29):
        free_plan = free.update(0.0, free_plan, REF_L + pulled, REF_R + pulled, REF_L, REF_R, FRAME, 0.01)
    assert min(math.hypot(s.x - obstacle.x, s.y - obstacle.y) for s in free_plan.steps[1:]) < rho


def test_integral_keeps_a_steady_gait_after_the_error_vanishes():
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    pulled = np.array([0.05, 0.0, 0.0])
    for _ in range(500):                                 # 5 s of sustained pull
        plan = planner.update(0.0, _standing(), REF_L + pulled, REF_R + pulled, REF_L, REF_R, FRAME, 0.01)
    for _ in range(100):                                 # error back to zero for 1 s
        plan = planner.update(0.0, _standing(), REF_L, REF_R, REF_L, REF_R, FRAME, 0.01)
    assert planner.hand_error == pytest.approx([0.0, 0.0])
    assert planner.delta_p[0] == pytest.approx(0.1 * 0.05 * 5.0, rel=0.02)     # ki * int e
    steps = _local_steps(plan)
    assert all(s[0] == pytest.approx(planner.delta_p[0]) for s in steps)
    # anti-windup: the integral term stays within its bound
    for _ in range(3000):                               # 30 s at 0.15 m: far past the bound
        planner.update(0.0, _standing(), REF_L + 3 * pulled, REF_R + 3 * pulled, REF_L, REF_R, FRAME, 0.01)
    assert planner.pid.ki[0] * planner.pid.integral[0] == pytest.approx(0.2)


def test_pid_derivative_is_filtered():
    pid = HandErrorPid((1.0, 1.2), (0.1, 0.15), (0.1, 0.05), (0.2, 0.05), derivative_cutoff_hz=2.0)
    pid.update(np.zeros(2), 0.01)
    out = pid.update(np.array([0.01, 0.0]), 0.01)       # a 1 cm jump: raw derivative 1 m/s
    assert 0.0 < pid.derivative[0] < 0.2
    assert out[0] == pytest.approx(0.01 + 0.1 * pid.derivative[0] + 0.1 * 1e-4)


def test_never_raises_and_flags_failures():
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    plan0 = _standing()
    plan = planner.update(0.7, plan0, np.array([np.nan, 0, 0]), REF_R, REF_L, REF_R, FRAME, 0.01)
    assert planner.failures == 1 and planner.last_status.startswith('fallback')
    assert len(plan.steps) == GAIT.planned_steps + 1 and plan.steps[0] == plan0.steps[1]
    plan = planner.update(0.7, plan0, None, REF_R, REF_L, REF_R, FRAME, 0.01)
    assert planner.failures == 2


def test_params():
    p = FollowerPlannerParams()
    assert (p.kp, p.kd, p.ki) == ((1.0, 1.2), (0.1, 0.15), (0.1, 0.05))
    with pytest.raises(ParameterError, match='^kp'):
        FollowerPlannerParams.from_dict({'kp': [1.0, -1.2]})
    with pytest.raises(ParameterError, match='^follower.kpp'):
        FollowerPlannerParams.from_dict({'kpp': [1.0, 1.2]}, prefix='follower')
