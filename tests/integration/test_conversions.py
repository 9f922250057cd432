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


def _sensors(n: int = 3):
    from coop_control.sensors import SensorData

    return SensorData(0.07, np.arange(n, dtype=float), -np.arange(n, dtype=float), np.array([1.0, 2.0, 0.7]),
                      np.array([0.0, 0.0, 0.6, 0.8]), np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.0, 0.2]),
                      np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]), np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]]))


def test_sensor_bundle_round_trip_through_serialization_is_exact():
    from rclpy.serialization import deserialize_message, serialize_message

    from coop_msgs.msg import SensorBundle
    from coop_ros.conversions import fill_sensor_bundle, sensor_data_from_bundle

    st = _sensors()
    msg = deserialize_message(serialize_message(fill_sensor_bundle(SensorBundle(), 70_000_000, 7, st)), SensorBundle)
    assert msg.tick == 7 and time_to_ns(msg.header.stamp) == 70_000_000
    got = sensor_data_from_bundle(msg, 3)
    assert got.t_s == 0.07
    for field in ('joint_positions', 'joint_velocities', 'base_position_m', 'base_quat_xyzw',
                  'base_linear_velocity_mps', 'base_angular_velocity_rps', 'wrist_force_n', 'wrist_torque_nm'):
        np.testing.assert_array_equal(getattr(got, field), getattr(st, field), err_msg=field)


def test_sensor_bundle_with_wrong_joints_or_a_bad_base_gives_nan_for_the_gate():
    from coop_msgs.msg import SensorBundle
    from coop_ros.conversions import fill_sensor_bundle, sensor_data_from_bundle

    msg = fill_sensor_bundle(SensorBundle(), 0, 0, _sensors())
    assert np.all(np.isnan(sensor_data_from_bundle(msg, 4).joint_positions))      # another robot's joint count
    msg.base_orientation = np.array([0.0, 0.0, 0.0, 3.0])                          # far from unit norm
    got = sensor_data_from_bundle(msg, 3)
    assert np.all(np.isnan(got.base_position_m)) and np.isnan(got.base_quat_xyzw[3])
    np.testing.assert_array_equal(got.joint_positions, [0.0, 1.0, 2.0])            # the joints still come through
    msg.wrench_left = np.full(6, np.nan)
    assert np.all(np.isnan(sensor_data_from_bundle(msg, 3).wrist_force_n[0]))


def test_standard_topics_rebuilt_from_a_bundle_hold_its_readings():
    from coop_msgs.msg import SensorBundle
    from coop_ros.conversions import STANDARD_SENSOR_TOPICS, fill_sensor_bundle, standard_sensor_msgs

    st = _sensors()
    msgs = dict(standard_sensor_msgs('leader', fill_sensor_bundle(SensorBundle(), 5, 0, st), ['a', 'b', 'c']))
    assert set(msgs) == set(STANDARD_SENSOR_TOPICS)
    assert list(msgs['joint_states'].name) == ['a', 'b', 'c']
    np.testing.assert_array_equal(msgs['joint_states'].velocity, st.joint_velocities)
    pos, quat_wxyz, lin_base, ang = odometry_arrays(msgs['odom'])
    np.testing.assert_array_equal(pos, st.base_position_m)
    np.testing.assert_allclose(quat_wxyz, [0.8, 0.0, 0.0, 0.6])
    # the twist in the base frame (yawed by 2 atan(0.6 / 0.8))
    np.testing.assert_allclose(lin_base, [0.1 * (0.8**2 - 0.6**2), -2 * 0.6 * 0.8 * 0.1, 0.0], atol=1e-12)
    np.testing.assert_array_equal(wrench_array(msgs['wrench/right']), [4.0, 5.0, 6.0, 0.4, 0.5, 0.6])
    assert msgs['wrench/left'].header.frame_id == 'leader/left_wrist' and time_to_ns(msgs['odom'].header.stamp) == 5


def test_standard_topics_written_from_the_bundle_bytes_are_what_rclpy_serializes():
    """:func:`standard_sensor_cdr` on a serialized bundle: per topic, the length of rclpy's bytes of
    :func:`standard_sensor_msgs` and, deserialized by rclpy, the same message (rclpy leaves its alignment padding
    uninitialised, so the bytes themselves are compared through the messages)."""
    from rclpy.serialization import deserialize_message, serialize_message

    from coop_control.sensors import SensorData
    from coop_msgs.msg import SensorBundle
    from coop_ros.conversions import (
        STANDARD_SENSOR_TOPICS,
        fill_sensor_bundle,
        standard_sensor_cdr,
        standard_sensor_msgs,
    )
    from coop_ros.mcap_io import import_message_class

    rng = np.random.default_rng(3)
    for n_joints, names in ((3, ['a', 'bb', 'ccc']), (29, [f'joint_{k}' for k in range(29)])):
        quat = rng.normal(size=4)
        st = SensorData(12.345678901, rng.normal(size=n_joints), rng.normal(size=n_joints), rng.normal(size=3),
                        quat / np.linalg.norm(quat), rng.normal(size=3), rng.normal(size=3),
                        *(rng.normal(size=(2, 3)) for _ in range(4)))
        bundle = fill_sensor_bundle(SensorBundle(), 12_345_678_901, 1234, st)
        expected = dict(standard_sensor_msgs('follower', bundle, names))
        written = standard_sensor_cdr('follower', serialize_message(bundle), names)
        assert [rel for rel, _ in written] == list(expected) and set(expected) == set(STANDARD_SENSOR_TOPICS)
        for rel, data in written:
            cls = import_message_class(STANDARD_SENSOR_TOPICS[rel])
            assert len(data) == len(serialize_message(expected[rel])), rel
            assert deserialize_message(data, cls) == expected[rel], rel
