"""The agent node skeleton shared by the leader and the follower.

Subscribes (relative names, so the node's namespace ``/leader`` or ``/follower`` scopes them) to ``sensors``
(``coop_msgs/SensorBundle``: its own robot's joints, base odometry, wrist and sole wrenches of one tick) and, through
``use_sim_time``, to ``/clock``. Nothing else: a follower built on this skeleton cannot read what the leader knows.

Lockstep: each bundle stamped t_k ticks the role object once and ``joint_command`` stamped t_k is published,
then ``footstep_plan`` (when it changed) and ``gait_state``. A repeated stamp (the sim resends on discovery
races) republishes the same command. Real-time mode (the sim's ``--realtime``) is the same code: the sim
stamps sensors on the wall clock and holds commands. The node is served by a :class:`coop_ros.wait_loop.WaitLoop`
(no executor); with ``--timing FILE`` it saves the parts of its ticks (:mod:`coop_ros.node_timing`).

``--control-timer`` (over an impaired link, :mod:`coop_sim.network`): every control period ticks; a period in
which no new bundle came ends, when the next one starts (its ``/clock`` or its first bundle's ``tick``), in a
tick on the held inputs one period after the last tick; a bundle older than the last tick is stale (counted,
never used).

``fault`` (``std_msgs/String``, ``"<kind> <agent>"``) carries the sim's fault events that stop this agent
(``leader_crash``, ``follower_crash``): on one naming this agent the process stops at once, as a crashed computer
would. A ``follower_blocked`` event (``"follower_blocked <agent> <until_s>"``) tells the role its way is blocked from
the event's receipt until that sim time (:meth:`coop_control.follower_role.FollowerRole.block`).
"""

from __future__ import annotations

import os
import signal
import time
from typing import Protocol

from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from coop_control.carrier_role import RoleOutput
from coop_control.constants import CONTROL_PERIOD_S
from coop_control.follower_role import parse_block
from coop_control.sensors import SensorData
from coop_msgs.msg import FootstepPlan as FootstepPlanMsg
from coop_msgs.msg import GaitState, JointCommand, SensorBundle
from coop_ros.conversions import (
    footstep_plan_msg,
    joint_command_msg,
    ns_to_s,
    s_to_ns,
    sensor_data_from_bundle,
    time_to_ns,
)
from coop_ros.node_timing import NodeTiming
from coop_ros.qos import CONTROL_QOS, TELEMETRY_QOS

CONTROL_PERIOD_NS = s_to_ns(CONTROL_PERIOD_S)


def add_timing_argument(parser) -> None:
    """``--timing FILE``: an agent node saves the parts of its ticks there on exit (``scripts/bench.sh --ros``)."""
    import pathlib

    parser.add_argument('--timing', type=pathlib.Path, default=None, metavar='FILE',
                        help='save the wall-time parts of every tick (publish, latency, conversion, control, idle; '
                             '.npz) to FILE on exit')


def add_control_timer_argument(parser) -> None:
    """``--control-timer``: every period ticks; one without a new bundle ticks on the held inputs (coop_sim.network)."""
    parser.add_argument('--control-timer', action='store_true',
                        help='tick every control period: a period without a new sensor bundle ends, at the next '
                             '/clock, in a tick on the held inputs (the sim starts agents so on an impaired link)')


FIRST_ANSWER_MATCH_TIMEOUT_S = 2.0     # the longest the first answer waits for its publishers' matches


class Role(Protocol):
    """What the node needs from a coop_control role object."""

    robot: object

    def tick(self, raw: SensorData) -> RoleOutput | None: ...


class AgentNode(Node):
    """Thin node: sensor bundle -> :class:`SensorData` -> ``role.tick`` -> messages."""

    def __init__(self, node_name: str, namespace: str, role: Role, joint_names: tuple[str, ...],
                 timing: NodeTiming | None = None, control_timer: bool = False, **kwargs):
        kwargs.setdefault('start_parameter_services', False)     # no services: the wait loop serves subscriptions
        super().__init__(node_name, namespace=namespace,
                         parameter_overrides=[Parameter('use_sim_time', Parameter.Type.BOOL, True)], **kwargs)
        self.role = role
        self.joint_names = tuple(joint_names)
        self.timing = timing or NodeTiming()
        self._idle_from: float | None = None
        self._answered: dict[int, JointCommand] = {}
        self.ticks = 0
        self.malformed = 0
        self.command_pub = self.create_publisher(JointCommand, 'joint_command', CONTROL_QOS)
        self.plan_pub = self.create_publisher(FootstepPlanMsg, 'footstep_plan', TELEMETRY_QOS)
        self.gait_pub = self.create_publisher(GaitState, 'gait_state', TELEMETRY_QOS)
        self.create_subscription(SensorBundle, 'sensors', self._on_sensors, CONTROL_QOS)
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
        self.stale_inputs = 0
        # the control timer (--control-timer, over an impaired link, coop_sim.network): period k starts at /clock t_k
        # or at the first bundle the sim sent in it (its ``tick``), whichever comes first; a period k-1 in which no
        # new bundle came ends then in a tick on the held inputs, one period after the last tick
        self.control_timer = control_timer
        self._last_tick_ns: int | None = None
        self._timer_k: int | None = None      # the last period the timer started
        self._fresh_k: int | None = None      # the period of the last bundle it ticked on (the bundle's ``tick``)
        self._timer_held_ns: int | None = None    # the stamp of its last held tick
        self._jump_handle = self.get_clock().create_jump_callback(
            JumpThreshold(min_forward=Duration(nanoseconds=1), min_backward=None, on_clock_change=False),
            post_callback=lambda _jump: self._on_clock_ns(self.get_clock().now().nanoseconds))

    def _on_sensors(self, msg: SensorBundle, msg_info: dict) -> None:
        t0 = time.perf_counter()
        timing = self.timing
        timing.add_latency(msg_info)
        if self._idle_from is not None:
            timing.add('idle', (t0 - self._idle_from) * 1e3)
        stamp = time_to_ns(msg.header.stamp)
        if self.control_timer:
            self._timer_tick(int(msg.tick))
        if stamp in self._answered and not (self.control_timer and stamp == self._timer_held_ns):
            if stamp == self._held_stamp:   # sensors are back: the next /clock must not hold again
                self._last_sensor_stamp_ns = stamp
            else:                           # the sim resent this tick's sensors: repeat the answer
                self.command_pub.publish(self._answered[stamp])
            return
        last = self._last_sensor_stamp_ns
        if self.control_timer:
            stale = ((last is not None and stamp <= last)
                     or (self._last_tick_ns is not None and stamp < self._last_tick_ns))
        else:
            stale = last is not None and stamp < last
        if stale:
            self.stale_inputs += 1          # not newer than what it ticked on: never used twice, nor after a newer one
            return
        sensors = sensor_data_from_bundle(msg, len(self.joint_names))
        timing.add_since('conversion', t0)
        self._tick(stamp, sensors, t0, int(msg.tick))
        self._idle_from = time.perf_counter()

    def _on_fault(self, msg: String) -> None:
        """A fault event naming this agent: it stops abruptly (SIGKILL, no clean shutdown, no last command); a
        block is passed to the role."""
        me = self.get_namespace().strip('/')
        block = parse_block(msg.data)
        if block is not None:
            if block[0] == me and hasattr(self.role, 'block'):
                self.role.block(ns_to_s(self.get_clock().now().nanoseconds), block[1])
            return
        kind, _, agent = msg.data.partition(' ')
        if agent == me:
            self.get_logger().error(f'{kind}: this agent stops now')
            os.kill(os.getpid(), signal.SIGKILL)

    def _on_clock_ns(self, stamp: int) -> None:
        """No complete sensor set for longer than the gate's stale limit: tick on the clock, holding. With the
        control timer: a period without a new bundle ends in a held tick one period after the last tick."""
        if self.control_timer:
            self._timer_tick(int(round(stamp / CONTROL_PERIOD_NS)))
            return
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
                self._held_stamp = stamp  # answered without sensors (see _on_sensors)

    def _timer_tick(self, k: int) -> None:
        """Period ``k`` starts: a held tick if period k-1 brought no new bundle."""
        if self._timer_k is not None and k <= self._timer_k:
            return
        self._timer_k = k
        if k > 0 and self._fresh_k != k - 1 and self._last_tick_ns is not None:
            held = getattr(self.role, 'tick_without_sensors', None)
            self._last_tick_ns += CONTROL_PERIOD_NS
            out = held(ns_to_s(self._last_tick_ns)) if held is not None else None
            if out is not None:
                self.held_ticks += 1
                self._timer_held_ns = self._last_tick_ns
                self._publish(self._last_tick_ns, out, time.perf_counter())

    def _tick(self, stamp_ns: int, sensors: SensorData, t0: float, period: int | None = None) -> None:
        self._last_tick_ns = stamp_ns
        self._fresh_k = period
        self._last_sensor_stamp_ns = stamp_ns
        self._held_stamp = None
        t1 = time.perf_counter()
        out = self.role.tick(sensors)
        self.timing.add_since('control', t1)
        if out is None:     # no valid state yet: nothing safe to command
            self.malformed += 1
            return
        self._publish(stamp_ns, out, t0)

    def _await_matches(self, timeout_s: float = FIRST_ANSWER_MATCH_TIMEOUT_S) -> None:
        """Before the first answer: wait until each of this node's publishers has matched every subscription the
        graph shows on its topic (a recorder subscribed before the first tick), so that the first tick is recorded
        too; DDS matches a new publisher asynchronously, after the subscriptions appear in the graph."""
        deadline = time.monotonic() + timeout_s
        pubs = (self.command_pub, self.gait_pub, self.plan_pub)
        while time.monotonic() < deadline and any(
                pub.get_subscription_count() < self.count_subscribers(pub.topic_name) for pub in pubs):
            time.sleep(0.005)

    def _publish(self, stamp_ns: int, out: RoleOutput, t0: float) -> None:
        if self.ticks == 0:
            self._await_matches()
        timing = self.timing
        t1 = time.perf_counter()
        c = out.tick.command
        cmd = joint_command_msg(stamp_ns, c.names, c.position, c.velocity, c.effort, c.kp, c.kd, out.open_hands)
        t2 = timing.add_since('conversion', t1)
        self.command_pub.publish(cmd)
        publish_ms = (time.perf_counter() - t2) * 1e3
        self._answered = {stamp_ns: cmd}
        self.ticks += 1
        plan = out.tick.plan
        if plan is not None:
            key = tuple((s.x, s.y, s.theta) for s in plan.steps)
            if key != self._last_plan_key:
                self.plan_pub.publish(footstep_plan_msg(stamp_ns, plan))
                self._last_plan_key = key
        gait = self._gait_msg(stamp_ns, out, (time.perf_counter() - t0) * 1e3)
        t3 = time.perf_counter()
        self.gait_pub.publish(gait)
        timing.add('publish', publish_ms + (time.perf_counter() - t3) * 1e3)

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
    """Serve the node with a :class:`WaitLoop` until shutdown (Ctrl-C, SIGTERM); then save its timing, if asked."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    from coop_ros.wait_loop import WaitLoop

    loop = WaitLoop(node)
    try:
        while node.context.ok():
            loop.spin_once(1.0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.timing.save()
        loop.destroy()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
