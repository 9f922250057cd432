"""Message <-> numpy conversion for every topic of the stack (ARCHITECTURE.md, Topics).

All times cross the ROS boundary as integer nanoseconds (``stamp_ns``) so that lockstep matching of a
command to the sensor stamp it answers is exact; seconds (float) are for the maths. Conversions from
messages return ``None`` when a value is non-finite, so callers can reject and count bad input.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from coop_control.footstep import Foot, Footstep, FootstepPlan
from coop_msgs.msg import Footstep as FootstepMsg
from coop_msgs.msg import FootstepPlan as FootstepPlanMsg
from coop_msgs.msg import JointCommand as JointCommandMsg

NS_PER_S = 1_000_000_000


def ns_to_time(stamp_ns: int) -> Time:
    return Time(sec=int(stamp_ns // NS_PER_S), nanosec=int(stamp_ns % NS_PER_S))


def time_to_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def s_to_ns(t_s: float) -> int:
    return int(round(t_s * NS_PER_S))


def ns_to_s(stamp_ns: int) -> float:
    return stamp_ns / NS_PER_S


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
    msg.position = np.asarray(position, dtype=float).tolist()
    msg.velocity = np.asarray(velocity, dtype=float).tolist()
    msg.effort = np.asarray(effort, dtype=float).tolist()
    msg.kp = np.asarray(kp, dtype=float).tolist()
    msg.kd = np.asarray(kd, dtype=float).tolist()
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
