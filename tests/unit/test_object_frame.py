"""coop_sim.object_frame: world velocities in the carried object's frame, through the gait sway."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coop_control.rotations import rotation_2d
from coop_sim.object_frame import (
    GAIT_CYCLE_S,
    carried_point_velocity,
    object_frame_velocity,
    point_in_object_frame,
    to_object_frame,
    window_velocity,
    yaw_rate,
)

SPEED_MPS, TURN_RADPS = 0.1, 0.15          # a pure turn at constant speed: a circle of radius 0.67 m
REAR_M = np.array([-0.7, 0.0])             # the follower's point, behind the object centre (object frame)


SWAY_M = 0.03                              # lateral CoM sway amplitude


def _turn(sway_m: float = SWAY_M, duration_s: float = 30.0):
    """The object on a circle, and a follower carried rigidly at REAR_M that sways sideways (one gait cycle) and
    back and forth (one step) in the object frame, as a walking CoM does."""
    t = np.arange(0.0, duration_s, 0.01)
    yaw = TURN_RADPS * t
    radius = SPEED_MPS / TURN_RADPS
    obj = np.stack([radius * np.sin(yaw), radius * (1 - np.cos(yaw))], axis=1)
    sway = np.stack([0.3 * sway_m * np.sin(2 * math.pi * t / (0.5 * GAIT_CYCLE_S)),
                     sway_m * np.sin(2 * math.pi * t / GAIT_CYCLE_S)], axis=1)
    follower = np.array([o + rotation_2d(a) @ (REAR_M + s) for o, a, s in zip(obj, yaw, sway, strict=True)])
    return t, obj, yaw, follower


def test_in_a_pure_turn_the_object_frame_forward_velocity_is_constant():
    t, obj, yaw, follower = _turn()
    t_mid, v = object_frame_velocity(t, follower, yaw)
    inside = t_mid > 1.0
    commanded = carried_point_velocity(np.tile([SPEED_MPS, 0.0, TURN_RADPS], (len(t_mid), 1)), REAR_M)
    # the chord of an arc over one gait cycle is shorter than the arc by sinc(w T / 2): 0.15 %
    chord = math.sin(0.5 * TURN_RADPS * GAIT_CYCLE_S) / (0.5 * TURN_RADPS * GAIT_CYCLE_S)
    # within the gait sway: a sideways offset s turning at w moves w * s forward (+-0.0045 m/s here)
    assert np.ptp(v[inside, 0]) < 2 * TURN_RADPS * SWAY_M + 0.001
    assert v[inside, 0] == pytest.approx(commanded[inside, 0] * chord, abs=TURN_RADPS * SWAY_M + 0.001)
    assert v[inside, 1] == pytest.approx(commanded[inside, 1] * chord, abs=0.004)   # -0.7 * 0.15 sideways
    # the world x velocity of the same motion swings through the whole speed range as the object turns
    _, v_world = window_velocity(t, follower)
    assert np.ptp(v_world[:, 0]) > 0.2
    # the object itself: forward at the commanded speed, no lateral motion, the commanded yaw rate
    _, v_obj = object_frame_velocity(t, obj, yaw)
    assert v_obj[:, 0] == pytest.approx(SPEED_MPS * chord, abs=1e-6)
    assert v_obj[:, 1] == pytest.approx(0.0, abs=1e-6)
    _, w = yaw_rate(t, np.arctan2(np.sin(yaw), np.cos(yaw)))     # wrapped yaw: unwrapped before differencing
    assert w == pytest.approx(TURN_RADPS, abs=1e-9)


def test_the_window_of_one_step_would_show_the_lateral_sway():
    t, _, yaw, follower = _turn()
    _, cycle = object_frame_velocity(t, follower, yaw, GAIT_CYCLE_S)
    _, step = object_frame_velocity(t, follower, yaw, 0.5 * GAIT_CYCLE_S)
    assert np.ptp(step[100:, 1]) > 10 * np.ptp(cycle[100:, 1])


def test_frames_and_carried_points():
    assert to_object_frame(np.array([[0.0, 1.0]]), math.pi / 2) == pytest.approx(np.array([[1.0, 0.0]]))
    assert point_in_object_frame([1.0, 2.0], [1.0, 1.0], math.pi / 2) == pytest.approx([1.0, 0.0])
    assert carried_point_velocity(np.array([[0.1, 0.0, 0.2]]), [-0.5, 0.25]) == pytest.approx(
        np.array([[0.1 - 0.05, -0.1]]))
    t_mid, v = window_velocity(np.arange(3) * 0.01, np.zeros(3))
    assert len(t_mid) == 0 and len(v) == 0                       # shorter than one window
