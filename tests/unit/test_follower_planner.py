"""Follower planner (Sect. V): transportation axis, PID on the hand displacement, footstep QP with obstacles."""

import math

import numpy as np
import pytest

from coop_control.follower_planner import (
    FollowerFootstepPlanner,
    FollowerPlannerParams,
    HandErrorPid,
    WindowMean,
    pivot_shift,
    transportation_angle,
)
from coop_control.footstep import Foot, Footstep, GaitParams, initial_plan
from coop_control.local_frame import LocalFrame
from coop_control.obstacles import Obstacle
from coop_control.params import ParameterError
from coop_control.rotations import rotation_2d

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
    half = 0.5 * np.array(params.limits.step_region_m)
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


def test_transportation_angle_case_can_be_forced():
    left, right = np.array([0.25, 0.03]), np.array([0.2, -0.03])          # 7.8 cm apart: regular by distance
    assert transportation_angle(left, right) == pytest.approx(math.atan2(-0.05, 0.06))
    assert transportation_angle(left, right, degenerate=True) == pytest.approx(math.atan2(0.0, 0.225))
    assert transportation_angle(left, left + 1e-3, degenerate=False) == pytest.approx(math.atan2(1e-3, -1e-3))


# one vertical handle (paper Sim. 3): both reference hands at P, one above the other
ONE_L = np.array([0.22, 0.0, 0.84])
ONE_R = np.array([0.22, 0.0, 0.76])


def test_one_point_grasp_stays_degenerate_when_the_two_admittances_drift_apart():
    """The internal (squeeze) force on one handle moves the two admittance positions apart by cm; the axis
    must stay the line F -> P (the midpoint), not the normal to that short segment (+-pi/2 here)."""
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    common = np.array([0.0, 0.011, 0.0])                 # P pulled 1.1 cm to the left: turn left by 0.05 rad
    squeeze = np.array([0.03, -0.04, 0.0])               # 10 cm apart in xy, opposite on the two hands
    planner.update(0.0, _standing(), ONE_L + common + squeeze, ONE_R + common - squeeze, ONE_L, ONE_R, FRAME, 0.01)
    assert planner.delta_theta == pytest.approx(math.atan2(0.011, 0.22), abs=1e-9)
    planner.update(0.0, _standing(), ONE_L + common - squeeze, ONE_R + common + squeeze, ONE_L, ONE_R, FRAME, 0.01)
    assert planner.delta_theta == pytest.approx(math.atan2(0.011, 0.22), abs=1e-9)   # same sign, same value


@pytest.mark.parametrize('delta_theta', [-0.3, -0.05, 0.1, 0.3])
def test_pivot_shift_is_a_rotation_about_the_pivot(delta_theta):
    p_ref = np.array([0.22, 0.0])
    # beyond 0: the hands' point P does not move when the body turns about it
    shift = pivot_shift(p_ref, delta_theta, 0.0)
    np.testing.assert_allclose(shift + rotation_2d(delta_theta) @ p_ref, p_ref, atol=1e-12)
    # the pivot 0.5 m beyond P: that point stays, and F's origin swings out of the turn (y against delta_theta)
    shift = pivot_shift(p_ref, delta_theta, 0.5)
    np.testing.assert_allclose(shift + rotation_2d(delta_theta) @ [0.72, 0.0], [0.72, 0.0], atol=1e-12)
    assert shift[1] * delta_theta < 0 and abs(shift[1]) == pytest.approx(0.72 * abs(math.sin(delta_theta)))
    np.testing.assert_allclose(pivot_shift(p_ref, 0.0, 0.5), 0.0, atol=1e-15)


def test_degenerate_turn_steps_out_of_the_curve_regular_does_not():
    params = FollowerPlannerParams(pivot_beyond_grasp_m=0.5)
    planner = FollowerFootstepPlanner(params, GAIT)
    left_pull = np.array([0.0, 0.011, 0.0])
    plan = planner.update(0.0, _standing(), ONE_L + left_pull, ONE_R + left_pull, ONE_L, ONE_R, FRAME, 0.01)
    dth = planner.delta_theta
    assert dth > 0
    np.testing.assert_allclose(planner.pivot_shift_m, pivot_shift([0.22, 0.0], dth, 0.5), atol=1e-12)
    first = _local_steps(plan)[0]
    lateral = plan.steps[1].foot.lateral_sign * GAIT.step_width_m
    assert first[1] - lateral == pytest.approx(planner.delta_p[1] + planner.pivot_shift_m[1], abs=1e-12)
    assert planner.pivot_shift_m[1] < 0                  # turning left about a point ahead: the feet go right
    # side-by-side hands (regular axis): no pivot shift, the paper's Delta p alone
    regular = FollowerFootstepPlanner(params, GAIT)
    rot = rotation_2d(0.1)
    regular.update(0.0, _standing(), np.r_[rot @ REF_L[:2], 0.8], np.r_[rot @ REF_R[:2], 0.8], REF_L, REF_R, FRAME,
                   0.01)
    assert regular.delta_theta == pytest.approx(0.1)
    np.testing.assert_allclose(regular.pivot_shift_m, 0.0)


def test_window_mean_averages_the_last_window_only():
    mean = WindowMean(1.0)
    assert mean.update(0.0, 2.0) == pytest.approx(2.0)           # fewer samples than a window: all of them
    assert mean.update(0.5, 4.0) == pytest.approx(3.0)
    assert mean.update(1.0, 6.0) == pytest.approx(5.0)           # t = 0 left the window (0, 1]
    assert mean.update(3.0, -1.0) == pytest.approx(-1.0)


def _pivot_shifts(window_steps: int, angle_at) -> tuple[np.ndarray, FollowerFootstepPlanner]:
    """Lateral pivot shift each tick over two gait cycles, the hands' axis at ``angle_at(t)`` in F."""
    params = FollowerPlannerParams(pivot_regular_grasp=True, pivot_beyond_grasp_m=1.1, pivot_window_steps=window_steps)
    planner = FollowerFootstepPlanner(params, GAIT)
    plan, shifts = _standing(), []
    for k in range(int(round(4 * GAIT.step_duration_s / 0.01))):
        t = 0.01 * k
        rot = rotation_2d(angle_at(t))
        plan = planner.update(t, plan, np.r_[rot @ REF_L[:2], 0.8], np.r_[rot @ REF_R[:2], 0.8], REF_L, REF_R,
                              FRAME, 0.01)
        shifts.append(planner.pivot_shift_m[1])
    return np.array(shifts), planner


def test_pivot_window_removes_the_gait_sway_and_keeps_a_turn():
    """The hands' axis swaying +-0.045 rad at the gait frequency (as measured walking): 1.3 m from the pivot this
    tick's angle moves the step targets up to 6 cm sideways; its mean over a gait cycle does not. A steady yaw lag
    (a turn) gives the same shift either way once a cycle has passed."""
    cycle_s = 2 * GAIT.step_duration_s
    def sway(t):
        return 0.045 * math.sin(2 * math.pi * t / cycle_s)
    raw, _ = _pivot_shifts(0, sway)
    averaged, _ = _pivot_shifts(2, sway)
    after_a_cycle = slice(int(round(cycle_s / 0.01)), None)
    assert np.max(np.abs(raw[after_a_cycle])) > 0.055
    assert np.max(np.abs(averaged[after_a_cycle])) < 0.002
    turn, planner = _pivot_shifts(2, lambda t: 0.02)
    assert planner.pivot_theta == pytest.approx(0.02)
    np.testing.assert_allclose(planner.pivot_shift_m, pivot_shift(0.5 * (REF_L + REF_R)[:2], 0.02, 1.1), atol=1e-12)


def test_negative_pivot_is_rejected():
    with pytest.raises(ParameterError, match='pivot_beyond_grasp_m'):
        FollowerPlannerParams(pivot_beyond_grasp_m=-0.1).validate()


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
    rho = obstacle.radius_m + params.limits.obstacle_margin_m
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


def test_positions_after_the_first_step_use_r_f_times_r_delta_theta():
    """Sect. V: p^1 = p^0 + R_F (Delta p +- (0, ell)) and p^j = p^{j-1} + R_F R(Delta theta) (Delta p +- (0, ell))
    for j >= 2, with a support foot yaw and a Delta theta both non-zero (nothing saturated)."""
    yaw_f, turn = 0.5, 0.2
    frame = LocalFrame(np.zeros(2), yaw_f)
    rot = rotation_2d(turn)
    shift = np.array([0.065, -0.0397])                  # with the rotated hands: e_h about (0.06, 0.01)
    hands = [np.r_[rot @ ref[:2] + shift, ref[2]] for ref in (REF_L, REF_R)]
    planner = FollowerFootstepPlanner(FollowerPlannerParams(), GAIT)
    plan = planner.update(0.0, _standing(yaw_f), *hands, REF_L, REF_R, frame, 0.01)
    assert planner.delta_theta == pytest.approx(turn)
    assert planner.hand_error == pytest.approx([0.06, 0.01], abs=1e-3)
    delta_p = planner.delta_p
    assert np.all(np.abs(delta_p) < 0.5 * np.array(FollowerPlannerParams().limits.step_region_m))
    r_f = np.array([[math.cos(yaw_f), -math.sin(yaw_f)], [math.sin(yaw_f), math.cos(yaw_f)]])
    r_turn = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    expected = plan.steps[0].position
    for j, step in enumerate(plan.steps[1:], start=1):
        r_j = r_f if j == 1 else r_f @ r_turn
        expected = expected + r_j @ (delta_p + np.array([0.0, step.foot.lateral_sign * GAIT.step_width_m]))
        np.testing.assert_allclose(step.position, expected, atol=1e-9, err_msg=f'step {j}')
