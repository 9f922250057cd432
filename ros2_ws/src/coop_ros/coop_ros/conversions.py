"""Message <-> numpy conversion for every topic of the stack (ARCHITECTURE.md, Topics).

All times cross the ROS boundary as integer nanoseconds (``stamp_ns``) so that lockstep matching of a
command to the sensor stamp it answers is exact; seconds (float) are for the maths. Conversions from
messages return ``None`` when a value is non-finite, so callers can reject and count bad input.
"""

from __future__ import annotations

import array
import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from coop_control.constants import NS_PER_S
from coop_control.footstep import Foot, Footstep, FootstepPlan
from coop_control.rotations import matrix_from_quat_xyzw
from coop_control.sensors import SensorData
from coop_msgs.msg import Footstep as FootstepMsg
from coop_msgs.msg import FootstepPlan as FootstepPlanMsg
from coop_msgs.msg import JointCommand as JointCommandMsg
from coop_msgs.msg import SensorBundle
from coop_ros.cdr import CdrReader, CdrWriter


def ns_to_time(stamp_ns: int) -> Time:
    return Time(sec=int(stamp_ns // NS_PER_S), nanosec=int(stamp_ns % NS_PER_S))


def time_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def s_to_ns(t_s: float) -> int:
    return int(round(t_s * NS_PER_S))


def ns_to_s(stamp_ns: int) -> float:
    return stamp_ns / NS_PER_S


def float_sequence(values) -> array.array:
    """A ``float64[]`` field's value in the form rclpy takes as is (an ``array.array('d')``: no per-element check,
    one copy into the message)."""
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


# ---------------------------------------------------------------------------------------------
# Joint states and commands


def joint_state_msg(stamp_ns: int, names: Sequence[str], q: np.ndarray, qd: np.ndarray,
                    effort: np.ndarray | None = None) -> JointState:
    msg = JointState()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.name = list(names)
    msg.position = q.tolist()
    msg.velocity = qd.tolist()
    if effort is not None:
        msg.effort = effort.tolist()
    return msg


class JointOrder:
    """Maps a message's joint names to a fixed order, caching the permutation (names rarely change)."""

    def __init__(self, names: Sequence[str]):
        self.names = list(names)
        self._index = {n: i for i, n in enumerate(self.names)}
        self._cached_names: list[str] | None = None
        self._perm: np.ndarray | None = None

    def permutation(self, msg_names: Sequence[str]) -> np.ndarray | None:
        """Indices into the message arrays, in our order; None when a joint is missing."""
        if self._cached_names != list(msg_names):
            position = {n: i for i, n in enumerate(msg_names)}
            try:
                self._perm = np.array([position[n] for n in self.names], dtype=int)
            except KeyError:
                self._perm = None
            self._cached_names = list(msg_names)
        return self._perm

    def joint_state_arrays(self, msg: JointState) -> tuple[np.ndarray, np.ndarray] | None:
        """(q, qd) in our order, or None when joints are missing, arrays disagree or values are not finite."""
        perm = self.permutation(msg.name)
        if perm is None or len(msg.position) != len(msg.name) or len(msg.velocity) != len(msg.name):
            return None
        q = np.asarray(msg.position)[perm]
        qd = np.asarray(msg.velocity)[perm]
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            return None
        return q, qd


def joint_command_msg(stamp_ns: int, names: Sequence[str], position: np.ndarray, velocity: np.ndarray,
                      effort: np.ndarray, kp: np.ndarray, kd: np.ndarray, open_hands: bool = False) -> JointCommandMsg:
    msg = JointCommandMsg()
    msg.open_hands = bool(open_hands)
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.name = list(names)
    msg.position = float_sequence(position)
    msg.velocity = float_sequence(velocity)
    msg.effort = float_sequence(effort)
    msg.kp = float_sequence(kp)
    msg.kd = float_sequence(kd)
    return msg


def joint_command_arrays(msg: JointCommandMsg, order: JointOrder) -> dict[str, np.ndarray] | None:
    """The command's arrays in ``order``; None when malformed or non-finite."""
    perm = order.permutation(msg.name)
    n = len(msg.name)
    fields = ('position', 'velocity', 'effort', 'kp', 'kd')
    if perm is None or any(len(getattr(msg, f)) != n for f in fields):
        return None
    out = {f: np.asarray(getattr(msg, f))[perm] for f in fields}
    if not all(np.all(np.isfinite(v)) for v in out.values()):
        return None
    return out


# ---------------------------------------------------------------------------------------------
# Floating base


def odometry_msg(stamp_ns: int, position: np.ndarray, quaternion_wxyz: np.ndarray, linear_velocity: np.ndarray,
                 angular_velocity: np.ndarray, frame_id: str = 'world', child_frame_id: str = 'pelvis') -> Odometry:
    """Floating-base odometry; as REP 105, the twist is expressed in ``child_frame_id`` (the base)."""
    msg = Odometry()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    p = msg.pose.pose.position
    p.x, p.y, p.z = (float(v) for v in position)
    o = msg.pose.pose.orientation
    o.w, o.x, o.y, o.z = (float(v) for v in quaternion_wxyz)
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.linear.z = (float(v) for v in linear_velocity)
    t.angular.x, t.angular.y, t.angular.z = (float(v) for v in angular_velocity)
    return msg


def odometry_arrays(msg: Odometry) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(position, quaternion wxyz, linear velocity, angular velocity) or None when non-finite."""
    p, o, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    values = np.array([p.x, p.y, p.z, o.w, o.x, o.y, o.z, t.linear.x, t.linear.y, t.linear.z,
                       t.angular.x, t.angular.y, t.angular.z])
    if not np.all(np.isfinite(values)):
        return None
    quat = values[3:7]
    norm = float(np.linalg.norm(quat))
    if not 0.9 < norm < 1.1:
        return None
    return values[0:3], quat / norm, values[7:10], values[10:13]


# ---------------------------------------------------------------------------------------------
# Wrenches


def wrench_msg(stamp_ns: int, wrench6: np.ndarray, frame_id: str) -> WrenchStamped:
    msg = WrenchStamped()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.header.frame_id = frame_id
    f, tq = msg.wrench.force, msg.wrench.torque
    f.x, f.y, f.z, tq.x, tq.y, tq.z = (float(v) for v in wrench6)
    return msg


def wrench_array(msg: WrenchStamped) -> np.ndarray:
    """(fx, fy, fz, tx, ty, tz); may hold NaN: the caller's input gate decides."""
    f, t = msg.wrench.force, msg.wrench.torque
    return np.array([f.x, f.y, f.z, t.x, t.y, t.z])


# ---------------------------------------------------------------------------------------------
# Sensor bundles (one message per agent and tick on the control path)


def fill_sensor_bundle(msg: SensorBundle, stamp_ns: int, tick: int, sensors) -> SensorBundle:
    """Write the :class:`coop_control.sensors.SensorData` fields of ``sensors`` into ``msg`` (reused every tick)."""
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.tick = int(tick)
    msg.joint_positions = float_sequence(sensors.joint_positions)
    msg.joint_velocities = float_sequence(sensors.joint_velocities)
    msg.base_position = np.asarray(sensors.base_position_m, dtype=np.float64)
    msg.base_orientation = np.asarray(sensors.base_quat_xyzw, dtype=np.float64)
    msg.base_linear_velocity = np.asarray(sensors.base_linear_velocity_mps, dtype=np.float64)
    msg.base_angular_velocity = np.asarray(sensors.base_angular_velocity_rps, dtype=np.float64)
    msg.wrench_left = np.concatenate([sensors.wrist_force_n[0], sensors.wrist_torque_nm[0]])
    msg.wrench_right = np.concatenate([sensors.wrist_force_n[1], sensors.wrist_torque_nm[1]])
    msg.sole_wrench_left = np.concatenate([sensors.sole_force_n[0], sensors.sole_torque_nm[0]])
    msg.sole_wrench_right = np.concatenate([sensors.sole_force_n[1], sensors.sole_torque_nm[1]])
    return msg


def sensor_data_from_bundle(msg: SensorBundle, n_joints: int) -> SensorData:
    """The bundle as :class:`SensorData`; joints of the wrong count, a non-finite state or a quaternion far from unit
    norm come through as NaN (the input gate rejects and counts them), as NaN wrenches do."""
    nan3 = np.full(3, np.nan)
    q, qd = np.frombuffer(msg.joint_positions), np.frombuffer(msg.joint_velocities)
    if len(q) != n_joints or len(qd) != n_joints or not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        q, qd = np.full(n_joints, np.nan), np.full(n_joints, np.nan)
    else:
        q, qd = q.copy(), qd.copy()
    base = np.concatenate([msg.base_position, msg.base_orientation, msg.base_linear_velocity,
                           msg.base_angular_velocity])
    norm = float(np.linalg.norm(base[3:7]))
    if np.all(np.isfinite(base)) and 0.9 < norm < 1.1:
        pos, quat_xyzw, lin, ang = base[0:3], base[3:7] / norm, base[7:10], base[10:13]
    else:
        pos, quat_xyzw, lin, ang = nan3, np.array([0.0, 0.0, 0.0, np.nan]), nan3, nan3
    left, right = np.asarray(msg.wrench_left, dtype=float), np.asarray(msg.wrench_right, dtype=float)
    sole_l, sole_r = np.asarray(msg.sole_wrench_left, dtype=float), np.asarray(msg.sole_wrench_right, dtype=float)
    return SensorData(ns_to_s(time_to_ns(msg.header.stamp)), q, qd, pos, quat_xyzw, lin, ang,
                      np.array([left[:3], right[:3]]), np.array([left[3:], right[3:]]),
                      np.array([sole_l[:3], sole_r[:3]]), np.array([sole_l[3:], sole_r[3:]]))


SENSOR_BUNDLE_TYPE = 'coop_msgs/msg/SensorBundle'
STANDARD_SENSOR_TOPICS = {'joint_states': 'sensor_msgs/msg/JointState', 'odom': 'nav_msgs/msg/Odometry',
                          'wrench/left': 'geometry_msgs/msg/WrenchStamped',
                          'wrench/right': 'geometry_msgs/msg/WrenchStamped',
                          'sole_wrench/left': 'geometry_msgs/msg/WrenchStamped',
                          'sole_wrench/right': 'geometry_msgs/msg/WrenchStamped'}
"""The standard topics (relative to an agent's namespace, with their types) a sensor bundle is rebuilt into."""


_WRENCH_TOPICS = (('wrench/left', 'left_wrist', 'wrench_left'), ('wrench/right', 'right_wrist', 'wrench_right'),
                  ('sole_wrench/left', 'left_sole', 'sole_wrench_left'),
                  ('sole_wrench/right', 'right_sole', 'sole_wrench_right'))
"""The wrench topics of a bundle (relative topic, frame in the agent's namespace, bundle field), in the bundle's
order."""


def standard_sensor_msgs(agent: str, msg: SensorBundle, joint_names: Sequence[str]) -> list[tuple[str, object]]:
    """``(relative topic, message)`` of :data:`STANDARD_SENSOR_TOPICS` holding the bundle's readings: JointState,
    Odometry (twist in the base frame, REP 105), the two WrenchStamped in the wrist frames and the two in the sole
    frames."""
    stamp_ns = time_to_ns(msg.header.stamp)
    x, y, z, w = (float(v) for v in msg.base_orientation)
    rot = matrix_from_quat_xyzw(np.asarray(msg.base_orientation))
    return [
        ('joint_states', joint_state_msg(stamp_ns, joint_names, np.frombuffer(msg.joint_positions),
                                         np.frombuffer(msg.joint_velocities))),
        ('odom', odometry_msg(stamp_ns, msg.base_position, np.array([w, x, y, z]),
                              rot.T @ np.asarray(msg.base_linear_velocity), msg.base_angular_velocity,
                              child_frame_id=f'{agent}/pelvis')),
    ] + [(rel, wrench_msg(stamp_ns, getattr(msg, field), f'{agent}/{frame}')) for rel, frame, field in _WRENCH_TOPICS]


def standard_sensor_cdr(agent: str, data: bytes, joint_names: Sequence[str]) -> list[tuple[str, bytes]]:
    """:func:`standard_sensor_msgs` from and to serialized messages: ``(relative topic, CDR bytes)`` of the serialized
    bundle ``data``: what rclpy reads as those messages, at its lengths (zeros in the padding), without building them
    (the recorder's every-tick path; :mod:`coop_ros.cdr`)."""
    r = CdrReader(data)
    stamp_ns, _ = r.header()
    r.u64()                                                 # tick
    q, qd = r.double_sequence(), r.double_sequence()
    position, orientation_xyzw = r.doubles(3), r.doubles(4)
    linear, angular = r.doubles(3), r.doubles(3)
    wrenches = [r.doubles(6) for _ in range(4)]
    rot = matrix_from_quat_xyzw(np.frombuffer(orientation_xyzw))
    joints = CdrWriter()
    joints.header(stamp_ns, '')
    joints.string_sequence(joint_names)
    joints.double_sequence(q)
    joints.double_sequence(qd)
    joints.double_sequence(b'')                             # effort
    odom = CdrWriter()
    odom.header(stamp_ns, 'world')
    odom.string(f'{agent}/pelvis')
    odom.doubles(position + orientation_xyzw)              # pose.pose: position, orientation x y z w
    odom.doubles(bytes(288))                                # pose.covariance
    odom.doubles((rot.T @ np.frombuffer(linear)).tobytes() + angular)     # twist.twist: linear (base frame), angular
    odom.doubles(bytes(288))                                # twist.covariance
    out = [('joint_states', joints.to_bytes()), ('odom', odom.to_bytes())]
    for (rel, frame, _), wrench in zip(_WRENCH_TOPICS, wrenches, strict=True):
        w = CdrWriter()
        w.header(stamp_ns, f'{agent}/{frame}')
        w.doubles(wrench)
        out.append((rel, w.to_bytes()))
    return out


# ---------------------------------------------------------------------------------------------
# Footstep plans


def footstep_plan_msg(stamp_ns: int, plan: FootstepPlan) -> FootstepPlanMsg:
    """steps[0] is the current support foot (the plan's ``previous`` is internal to the MPC)."""
    msg = FootstepPlanMsg()
    msg.header.stamp = ns_to_time(stamp_ns)
    msg.header.frame_id = 'world'
    for s in plan.steps:
        m = FootstepMsg()
        m.x, m.y, m.theta = float(s.x), float(s.y), float(s.theta)
        m.foot = int(s.foot)
        m.t_start, m.duration = float(s.t_start_s), float(s.duration_s)
        msg.steps.append(m)
    return msg


def footsteps_from_msg(msg: FootstepPlanMsg) -> list[Footstep]:
    return [Footstep(s.x, s.y, s.theta, Foot(s.foot), s.t_start, s.duration) for s in msg.steps]


def finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)
