"""coop_ros conversions: round trips are exact, malformed or non-finite messages give None."""

from __future__ import annotations

import numpy as np

from coop_control.footstep import Foot, Footstep, FootstepPlan
from coop_ros.conversions import (
    JointOrder,
    footstep_plan_msg,
    footsteps_from_msg,
    joint_command_arrays,
    joint_command_msg,
    joint_state_msg,
    ns_to_time,
    odometry_arrays,
    odometry_msg,
    s_to_ns,
    time_to_ns,
    wrench_array,
    wrench_msg,
)


def test_stamps_are_exact_integer_nanoseconds():
    for k in (0, 1, 99, 123_456):
        ns = s_to_ns(k * 0.01)
        assert time_to_ns(ns_to_time(ns)) == ns == k * 10_000_000


def test_joint_state_reordered_by_name_and_nan_rejected():
    order = JointOrder(['a', 'b', 'c'])
    msg = joint_state_msg(0, ['c', 'a', 'b'], np.array([3.0, 1.0, 2.0]), np.array([30.0, 10.0, 20.0]))
    q, qd = order.joint_state_arrays(msg)
    np.testing.assert_array_equal(q, [1, 2, 3])
    np.testing.assert_array_equal(qd, [10, 20, 30])
    msg.position[0] = float('nan')
    assert order.joint_state_arrays(msg) is None
    missing = joint_state_msg(0, ['a', 'b'], np.zeros(2), np.zeros(2))
    assert order.joint_state_arrays(missing) is None


def test_joint_command_round_trip():
    order = JointOrder(['x', 'y'])
    msg = joint_command_msg(5, ['y', 'x'], np.array([2.0, 1.0]), np.array([0.2, 0.1]), np.array([20.0, 10.0]),
                            np.array([200.0, 100.0]), np.array([2.5, 1.5]))
    arrays = joint_command_arrays(msg, order)
    np.testing.assert_array_equal(arrays['position'], [1.0, 2.0])
    np.testing.assert_array_equal(arrays['kd'], [1.5, 2.5])
    msg.kp = [1.0]
    assert joint_command_arrays(msg, order) is None


def test_odometry_and_wrench_round_trip():
    q = np.array([np.cos(0.3), 0.0, 0.0, np.sin(0.3)])
    msg = odometry_msg(7, np.array([1.0, 2.0, 0.7]), q, np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.0, 0.2]))
    pos, quat, lin, ang = odometry_arrays(msg)
    np.testing.assert_allclose(quat, q)
    np.testing.assert_allclose(pos, [1.0, 2.0, 0.7])
    msg.pose.pose.orientation.w = float('inf')
    assert odometry_arrays(msg) is None
    w = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
    np.testing.assert_array_equal(wrench_array(wrench_msg(0, w, 'left_wrist')), w)


def test_footstep_plan_round_trip():
    steps = (Footstep(0.0, -0.1, 0.0, Foot.RIGHT, 1.0, 0.6), Footstep(0.1, 0.1, 0.05, Foot.LEFT, 1.6, 0.6))
    plan = FootstepPlan(steps, Footstep(0.0, 0.0, 0.0, Foot.LEFT, 0.4, 0.6))
    assert footsteps_from_msg(footstep_plan_msg(0, plan)) == list(steps)
