"""Run metrics: path and velocity errors against the reference, footprint-obstacle clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.obstacles import Obstacle
from coop_sim.metrics import (
    follower_velocity_rmse_mps,
    min_obstacle_clearance_m,
    object_path_rmse_m,
    percentiles_ms,
    rectangle_corners,
    rigid_point_reference_velocity,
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
