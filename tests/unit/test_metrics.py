"""Run metrics: path and velocity errors against the reference, footprint-obstacle clearance, whole-body tracking
(Savitzky-Golay acceleration and its fit, contact ZMP)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.constants import GRAVITY_MPS2
from coop_control.obstacles import Obstacle
from coop_sim.metrics import (
    com_acceleration_fit,
    contact_zmp_xy,
    follower_velocity_rmse_mps,
    min_obstacle_clearance_m,
    object_path_rmse_m,
    percentiles_ms,
    rectangle_corners,
    rigid_point_reference_velocity,
    savgol_derivative,
    slope_r2,
    support_margin_m,
    zmp_of_wrench,
    zmp_tracking_rmse_m,
)
from coop_sim.scenario import load_scenario, parse_scenario


def test_path_rmse_zero_on_reference_and_equal_to_offset():
    s1 = load_scenario('s1')
    t = np.linspace(0.0, 30.0, 301)
    ref = np.array([s1.reference_pose(ti)[:2] for ti in t])
    assert object_path_rmse_m(t, ref, s1) == pytest.approx(0.0, abs=1e-12)
    assert object_path_rmse_m(t, ref + [0.0, 0.07], s1) == pytest.approx(0.07)


def test_follower_velocity_rmse_for_a_perfect_and_a_lagging_follower():
    s1 = load_scenario('s1')
    t = np.arange(0.0, 30.0 + 1e-9, 0.01)
    start = np.array([-0.6, 0.0])
    perfect = np.array([start + s1.reference_pose(ti)[:2] for ti in t])
    assert follower_velocity_rmse_mps(t, perfect, s1, start) == pytest.approx(0.0, abs=1e-6)
    slow = start + 0.8 * (perfect - start)   # 20 % slower everywhere
    rmse = follower_velocity_rmse_mps(t, slow, s1, start)
    assert 0.2 * 0.05 < rmse < 0.2 * 0.10


def test_gait_cycle_windows_see_through_the_walking_sway_that_1_s_windows_count_as_error():
    s1 = load_scenario('s1')
    t = np.arange(0.0, 30.0 + 1e-9, 0.01)
    start = np.array([-0.6, 0.0])
    tracking = np.array([start + s1.reference_pose(ti)[:2] for ti in t])
    swaying = tracking + np.outer(0.058 * np.sin(2 * np.pi * t / 1.2), [0.0, 1.0])   # +-5.8 cm, two 0.6 s steps
    assert follower_velocity_rmse_mps(t, swaying, s1, start, window_s=1.2) < 0.002
    assert follower_velocity_rmse_mps(t, swaying, s1, start, window_s=1.0) > 0.02


def test_rigid_point_velocity_includes_rotation():
    scenario = parse_scenario({'name': 'spin', 'duration': 5.0, 'leader': {'velocity_profile': [[0, 0, 0, 0.5]]}})
    v = rigid_point_reference_velocity(scenario, 0.0, np.array([-1.0, 0.0]))
    assert v == pytest.approx([0.0, -0.5])   # omega x r with r = (-1, 0)


def test_footprint_clearance_cylinder_and_box():
    cylinder = Obstacle(kind='cylinder', x=1.0, y=0.0, radius_m=0.2, height_m=0.05)
    box = Obstacle(kind='box', x=0.0, y=1.0, size_m=(0.4, 0.4, 1.0), height_m=1.0)
    foot = (0.2, 0.0, 2.0, 0.1)  # foot 0.2 x 0.1 m
    # foot centred at the origin: front edge at x = 0.1, cylinder surface at x = 0.8
    assert min_obstacle_clearance_m([(0.0, 0.0, 0.0)], [cylinder], 0.2, 0.1) == pytest.approx(0.7)
    # rotated 90 degrees: the front edge is now at x = 0.05
    assert min_obstacle_clearance_m([(0.0, 0.0, math.pi / 2)], [cylinder], 0.2, 0.1) == pytest.approx(0.75)
    # box lower face at y = 0.8; foot top edge at y = 0.05
    assert min_obstacle_clearance_m([(0.0, 0.0, 0.0)], [box], 0.2, 0.1) == pytest.approx(0.75)
    # overlapping the cylinder gives a non-positive clearance
    assert min_obstacle_clearance_m([(0.95, 0.0, 0.0)], [cylinder], 0.2, 0.1) < 0
    assert min_obstacle_clearance_m([], [cylinder], *foot[:2]) is None
    assert min_obstacle_clearance_m([(0, 0, 0)], [], 0.2, 0.1) is None
    assert rectangle_corners(0, 0, 0, 2, 1).max(axis=0) == pytest.approx([1, 0.5])


def test_percentiles():
    p = percentiles_ms(range(1, 101))
    assert p['p50'] == pytest.approx(50.5) and p['max'] == 100


def test_savgol_second_derivative_of_a_parabola_and_a_sine():
    dt = 0.01
    t = np.arange(0.0, 5.0, dt)
    np.testing.assert_allclose(savgol_derivative(1.5 * t**2 - t, dt), 3.0, atol=1e-9)
    w = 2.0 * math.pi / 1.2                  # a gait-cycle sway
    acc = savgol_derivative(np.sin(w * t), dt)
    # a 0.21 s cubic window attenuates a 1.2 s sway by about 2 %
    np.testing.assert_allclose(acc[30:-30], -w**2 * np.sin(w * t[30:-30]), atol=0.03 * w**2)
    with pytest.raises(ValueError, match='Savitzky-Golay'):
        savgol_derivative(t[:10], dt)


def test_slope_and_r2_of_a_known_line_with_and_without_noise():
    x = np.linspace(-1.0, 1.0, 201)
    assert slope_r2(x, 0.7 * x + 0.1) == pytest.approx((0.7, 1.0))
    noise = np.random.default_rng(0).normal(0.0, 0.3, x.size)
    slope, r2 = slope_r2(x, 0.7 * x + noise)
    assert slope == pytest.approx(0.7, abs=0.1)
    assert 0.3 < r2 < 0.9
    assert all(math.isnan(v) for v in slope_r2(np.zeros(10), x[:10]))


def test_com_acceleration_fit_recovers_the_realised_fraction_of_a_commanded_sway():
    """The CoM realises 60 % of the lateral and 110 % of the forward acceleration commanded: the fit gives those
    slopes with R^2 ~ 1, from the samples after 2 s only (before them the CoM does something else)."""
    dt = 0.01
    t = np.arange(0.0, 10.0, dt)
    w = 2.0 * math.pi / 1.2
    cmd = np.stack([0.3 * np.cos(0.5 * w * t), -0.4 * np.sin(w * t)], axis=1)
    com = np.stack([-1.1 * 0.3 / (0.5 * w) ** 2 * np.cos(0.5 * w * t) + 0.1 * t,
                    0.6 * 0.4 / w**2 * np.sin(w * t)], axis=1)
    early = t < 1.8                         # further than half a filter window before 2 s
    com[early] += np.random.default_rng(1).normal(0.0, 0.01, (int(np.sum(early)), 2))
    fit = com_acceleration_fit(t, com, cmd)
    assert fit['com_acc_slope']['x'] == pytest.approx(1.1, abs=0.02)      # the filter attenuates the sway ~2 %
    assert fit['com_acc_slope']['y'] == pytest.approx(0.6, abs=0.02)
    assert min(fit['com_acc_r2'].values()) > 0.999


def test_zmp_of_point_forces_is_their_normal_force_weighted_centre():
    points = np.array([[0.1, 0.2, 0.0], [-0.1, -0.1, 0.0], [0.3, 0.0, 0.0]])
    forces = np.array([[5.0, -2.0, 100.0], [0.0, 3.0, 50.0], [-1.0, 0.0, 250.0]])
    wrench = np.concatenate([forces.sum(axis=0), np.cross(points, forces).sum(axis=0)])
    expected = (points[:, :2] * forces[:, 2:]).sum(axis=0) / forces[:, 2].sum()
    np.testing.assert_allclose(zmp_of_wrench(wrench), expected, atol=1e-12)
    # the same forces applied 1 cm below the ground plane: the tangential forces shift the ZMP
    low = points - [0.0, 0.0, 0.01]
    wrench_low = np.concatenate([forces.sum(axis=0), np.cross(low, forces).sum(axis=0)])
    shift = 0.01 * forces[:, :2].sum(axis=0) / forces[:, 2].sum()
    np.testing.assert_allclose(zmp_of_wrench(wrench_low), expected + shift, atol=1e-12)
    feet = np.stack([wrench, wrench_low])
    np.testing.assert_allclose(contact_zmp_xy(feet), (2 * expected + shift) / 2, atol=1e-12)
    assert np.all(np.isnan(zmp_of_wrench(np.zeros(6))))


def test_zmp_tracking_rmse_skips_the_start_and_samples_without_contact():
    t = np.arange(0.0, 4.0, 0.01)
    planned = np.zeros((t.size, 2))
    contact = np.tile([0.03, 0.04], (t.size, 1))
    contact[t < 2.0] = 1.0
    contact[-5:] = np.nan
    assert zmp_tracking_rmse_m(t, planned, contact) == pytest.approx(0.05)


def test_lip_disturbance_of_a_horizontal_hand_force_and_of_a_hand_moment():
    """At rest (no L_dot, z_c'' = 0) with the ZMP under the CoM: a horizontal force f at the CoM's height gives
    w = f / m; a moment n_y about the CoM gives w_x = n_y / (m z_c) (S rotates by -pi/2); a vertical force beyond the
    nominal one tilts the pendulum by (f_bar_z - f_z) / (m z_c) (c - z)."""
    from coop_sim.metrics import lip_disturbance_xy

    m, z_c = 30.0, 0.6
    eta = math.sqrt(GRAVITY_MPS2 / z_c)
    com = np.array([[0.1, -0.2, z_c]])
    zero = np.zeros((1, 3))
    w = lip_disturbance_xy(m, eta, com, [0.0], zero, [[6.0, -3.0, 0.0]], zero, com[:, :2])
    np.testing.assert_allclose(w, [[6.0 / m, -3.0 / m]])
    w = lip_disturbance_xy(m, eta, com, [0.0], zero, zero, [[0.0, 1.2, 0.0]], com[:, :2])
    np.testing.assert_allclose(w, [[1.2 / (m * z_c), 0.0]], atol=1e-12)
    w = lip_disturbance_xy(m, eta, com, [0.0], [[0.0, 1.2, 0.0]], zero, [[0.0, 1.2, 0.0]], com[:, :2])
    np.testing.assert_allclose(w, 0.0, atol=1e-12)                   # the moment spent on L_dot is no disturbance
    w = lip_disturbance_xy(m, eta, com, [0.0], zero, [[0.0, 0.0, -20.0]], zero, com[:, :2] - [[0.02, 0.0]])
    np.testing.assert_allclose(w, [[20.0 / (m * z_c) * 0.02, 0.0]], atol=1e-12)


def test_observer_ratio_of_an_exact_a_biased_and_a_zero_estimate():
    from coop_sim.metrics import observer_w_rmse_ratio

    t = np.arange(0.0, 5.0, 0.01)
    true_w = np.stack([0.5 + 0.1 * np.sin(t), 0.2 * np.cos(3 * t)], axis=1)
    true_w[t < 1.0] = 50.0                                            # the first second does not count
    assert observer_w_rmse_ratio(t, true_w, true_w) == {'x': 0.0, 'y': 0.0}
    zero = observer_w_rmse_ratio(t, np.zeros_like(true_w), true_w)
    assert zero['x'] == pytest.approx(1.0) and zero['y'] == pytest.approx(1.0)
    biased = observer_w_rmse_ratio(t, true_w + [0.05, 0.0], true_w)
    rms_x = np.sqrt(np.mean(true_w[t > 1.0, 0] ** 2))
    assert biased['x'] == pytest.approx(0.05 / rms_x)


def test_support_margin_is_the_signed_distance_to_the_polygon_edge():
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]])
    assert support_margin_m([0.1, 0.05], square) == pytest.approx(0.05)       # centre: the nearer edges
    assert support_margin_m([0.19, 0.05], square) == pytest.approx(0.01)
    assert support_margin_m([0.25, 0.05], square) == pytest.approx(-0.05)     # outside: negative
    two_feet = np.vstack([square, square + [0.0, 0.2]])                       # the hull spans the gap
    assert support_margin_m([0.1, 0.15], two_feet) == pytest.approx(0.1)
