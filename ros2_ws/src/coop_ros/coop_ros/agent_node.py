"""The agent node skeleton shared by the leader and the follower.

Subscribes (relative names, so the node's namespace ``/leader`` or ``/follower`` scopes them) to
``joint_states``, ``odom``, ``wrench/left``, ``wrench/right`` (wrists), ``sole_wrench/left`` and
``sole_wrench/right`` (the soles' force/torque sensors), and, through ``use_sim_time``, to
``/clock``. Nothing else: a follower built on this skeleton cannot read what the leader knows.

Lockstep: when all six sensor messages stamped t_k have arrived, the role object ticks once and
``joint_command`` stamped t_k is published, with ``footstep_plan`` and ``gait_state``. A repeated
stamp (the sim resends on discovery races) republishes the same command. Real-time mode (the sim's
``--realtime``) is the same code: the sim stamps sensors on the wall clock and holds commands.

``fault`` (``std_msgs/String``, ``"<kind> <agent>"``) carries the sim's fault events that stop this agent
(``leader_crash``): on one naming this agent the process stops at once, as a crashed computer would.
"""

from __future__ import annotations

import os
import signal
import time
from typing import Protocol

import numpy as np
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from coop_control.carrier_role import RoleOutput
from coop_control.sensors import SensorData
from coop_msgs.msg import FootstepPlan as FootstepPlanMsg
from coop_msgs.msg import GaitState, JointCommand
from coop_ros.conversions import (
    JointOrder,
    footstep_plan_msg,
    joint_command_msg,
    ns_to_s,
    odometry_arrays,
    time_to_ns,
    wrench_array,
)
from coop_ros.qos import CONTROL_QOS, TELEMETRY_QOS

SENSOR_TOPICS = ('joint_states', 'odom', 'wrench/left', 'wrench/right', 'sole_wrench/left', 'sole_wrench/right')


class Role(Protocol):
    """What the node needs from a coop_control role object."""

    robot: object

    def tick(self, raw: SensorData) -> RoleOutput | None: ...


class AgentNode(Node):
    """Thin node: messages -> :class:`SensorData` -> ``role.tick`` -> messages."""

    def __init__(self, node_name: str, namespace: str, role: Role, joint_names: tuple[str, ...], **kwargs):
        kwargs.setdefault('start_parameter_services', False)     # six services less in every executor wait
        super().__init__(node_name, namespace=namespace,
                         parameter_overrides=[Parameter('use_sim_time', Parameter.Type.BOOL, True)], **kwargs)
        self.role = role
        self.order = JointOrder(joint_names)
        self.joint_names = tuple(joint_names)
        self._pending: dict[int, dict[str, object]] = {}
        self._answered: dict[int, JointCommand] = {}
        self.ticks = 0
        self.malformed = 0
        self.command_pub = self.create_publisher(JointCommand, 'joint_command', CONTROL_QOS)
        self.plan_pub = self.create_publisher(FootstepPlanMsg, 'footstep_plan', TELEMETRY_QOS)
        self.gait_pub = self.create_publisher(GaitState, 'gait_state', TELEMETRY_QOS)
        self.create_subscription(JointState, 'joint_states', lambda m: self._on('joint_states', m), CONTROL_QOS)
        self.create_subscription(Odometry, 'odom', lambda m: self._on('odom', m), CONTROL_QOS)
        for topic in SENSOR_TOPICS[2:]:
            self.create_subscription(WrenchStamped, topic, lambda m, t=topic: self._on(t, m), CONTROL_QOS)
        self.create_subscription(String, 'fault', self._on_fault, CONTROL_QOS)
        self._last_plan_key: tuple | None = None
        # a dropped sensor stream: /clock keeps coming, so the agent still ticks (and holds) on it. The node's
        # own sim-time subscription already reads /clock: a jump callback on every forward step of the clock
        # costs no second subscription (nor a second callback per tick in the executor)
        from rclpy.clock import JumpThreshold
        from rclpy.duration import Duration

        self._last_sensor_stamp_ns: int | None = None
        self._held_stamp: int | None = None   # the stamp last answered by a held tick (no sensors)
        self.held_ticks = 0
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=Duration(nanoseconds=1), min_backward=None, on_clock_change=False),
            post_callback=lambda _jump: self._on_clock_ns(self.get_clock().now().nanoseconds))

    def _on(self, topic: str, msg) -> None:
        stamp = time_to_ns(msg.header.stamp)
        if stamp in self._answered:
            if stamp == self._held_stamp:   # sensors are back: the next /clock must not hold again
                self._last_sensor_stamp_ns = stamp
            elif topic == 'joint_states':   # the sim resent this tick's sensors: repeat the answer
                self.command_pub.publish(self._answered[stamp])
            return
        bucket = self._pending.setdefault(stamp, {})
        bucket[topic] = msg
        if len(bucket) == len(SENSOR_TOPICS):
            del self._pending[stamp]
            for old in [s for s in self._pending if s < stamp]:   # a tick that never completed is dropped
                del self._pending[old]
            self._tick(stamp, bucket)

    def _on_fault(self, msg: String) -> None:
        """A fault event naming this agent: it stops abruptly (SIGKILL, no clean shutdown, no last command)."""
        kind, _, agent = msg.data.partition(' ')
        if agent == self.get_namespace().strip('/'):
            self.get_logger().error(f'{kind}: this agent stops now')
            os.kill(os.getpid(), signal.SIGKILL)

    def _on_clock_ns(self, stamp: int) -> None:
        """No complete sensor set for longer than the gate's stale limit: tick on the clock, holding."""
        last = self._last_sensor_stamp_ns
        gate = getattr(self.role, 'gate', None)
        if last is None or gate is None or stamp in self._answered:
            return
        if stamp - last > int(gate.params.stale_after_s * 1e9):
            held = getattr(self.role, 'tick_without_sensors', None)
            out = held(ns_to_s(stamp)) if held is not None else None
            if out is not None:
                self.held_ticks += 1
                self._publish(stamp, out, time.perf_counter())
                self._held_stamp = stamp  # answered without sensors (see _on)

    def _sensor_data(self, stamp_ns: int, msgs: dict[str, object]) -> SensorData:
        nan3 = np.full(3, np.nan)
        n = len(self.joint_names)
        joints = self.order.joint_state_arrays(msgs['joint_states'])
        q, qd = joints if joints is not None else (np.full(n, np.nan), np.full(n, np.nan))
        odom = odometry_arrays(msgs['odom'])
        if odom is None:
            pos, quat_wxyz, lin_base, ang = nan3, np.array([np.nan, 0, 0, 0]), nan3, nan3
        else:
            pos, quat_wxyz, lin_base, ang = odom
        quat_xyzw = np.array([quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]])
        from coop_control.rotations import matrix_from_quat_xyzw

        lin_world = matrix_from_quat_xyzw(quat_xyzw) @ lin_base if odom is not None else nan3
        left, right = wrench_array(msgs['wrench/left']), wrench_array(msgs['wrench/right'])
        sole_l, sole_r = wrench_array(msgs['sole_wrench/left']), wrench_array(msgs['sole_wrench/right'])
        return SensorData(ns_to_s(stamp_ns), q, qd, pos, quat_xyzw, lin_world, ang,
                          np.array([left[:3], right[:3]]), np.array([left[3:], right[3:]]),
                          np.array([sole_l[:3], sole_r[:3]]), np.array([sole_l[3:], sole_r[3:]]))

    def _tick(self, stamp_ns: int, msgs: dict[str, object]) -> None:
        t0 = time.perf_counter()
        self._last_sensor_stamp_ns = stamp_ns
        self._held_stamp = None
        out = self.role.tick(self._sensor_data(stamp_ns, msgs))
        if out is None:     # no valid state yet: nothing safe to command
            self.malformed += 1
            return
        self._publish(stamp_ns, out, t0)

    def _publish(self, stamp_ns: int, out: RoleOutput, t0: float) -> None:
        c = out.tick.command
        cmd = joint_command_msg(stamp_ns, c.names, c.position, c.velocity, c.effort, c.kp, c.kd, out.open_hands)
        self.command_pub.publish(cmd)
        self._answered = {stamp_ns: cmd}
        self.ticks += 1
        plan = out.tick.plan
        if plan is not None:
            key = tuple((s.x, s.y, s.theta) for s in plan.steps)
            if key != self._last_plan_key:
                self.plan_pub.publish(footstep_plan_msg(stamp_ns, plan))
                self._last_plan_key = key
        self.gait_pub.publish(self._gait_msg(stamp_ns, out, (time.perf_counter() - t0) * 1e3))

    @staticmethod
    def _gait_msg(stamp_ns: int, out: RoleOutput, node_tick_ms: float) -> GaitState:
        from coop_ros.conversions import ns_to_time

        g = GaitState()
        g.header.stamp = ns_to_time(stamp_ns)
        g.header.frame_id = 'world'
        t = out.tick
        g.com.x, g.com.y, g.com.z = (float(v) for v in t.com_m)
        g.zmp.x, g.zmp.y = (float(v) for v in t.zmp_ref_xy)
        g.disturbance_estimate.x, g.disturbance_estimate.y = (float(v) for v in t.w_hat_xy)
        a = g.com_acceleration_command
        a.x, a.y, a.z = (float(v) for v in t.com_acceleration_ref_mps2)
        g.mpc_state = t.mpc_state
        g.delta_p.x, g.delta_p.y = (float(v) for v in out.delta_p_xy)
        g.delta_theta = float(out.delta_theta)
        g.average_hand_error.x, g.average_hand_error.y = (float(v) for v in out.hand_error_xy)
        g.support_foot = int(out.support_foot)
        g.status = out.status
        g.mpc_solve_ms = float(t.mpc_ms)
        g.footstep_solve_ms = float(out.footstep_ms)
        g.wbc_solve_ms = float(t.wbc_ms)
        g.tick_ms = float(node_tick_ms)
        g.rejected_inputs = int(out.rejected_inputs)
        g.solver_failures = int(out.solver_failures)
        return g


def spin_agent(node: AgentNode) -> int:
    """Spin on a SingleThreadedExecutor until shutdown (Ctrl-C, SIGTERM)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
