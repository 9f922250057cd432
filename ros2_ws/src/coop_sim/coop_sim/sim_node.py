"""sim_node: the MuJoCo world of a scenario, the only thing coupling the agents.

The episode loop (:mod:`coop_sim.episode_loop`) over ROS 2: :class:`RosTransport` publishes ``/clock`` and
per agent one ``sensors`` bundle a tick (``coop_msgs/SensorBundle``: that robot's joints, base odometry, wrist
and sole wrenches; the recorder rebuilds the standard ``joint_states``, ``odom``, ``wrench/left``, ``wrench/right`` from
it), the ground-truth ``/object/pose`` and ``true_disturbance`` when someone subscribes, takes each agent's
``joint_command`` back (applied as joint servos at every physics step), and tells a crashed agent on its
``fault`` topic. One :class:`coop_ros.wait_loop.WaitLoop` serves the commands and the telemetry (no executor);
``--timing FILE`` saves the parts of every tick (:mod:`coop_ros.node_timing`). With a human leader
(``leader.kind: human``) the sim moves the human's compliant hands itself, from the scenario's profile or from
``geometry_msgs/Twist`` on ``/human/cmd_vel`` once one arrives. A teleoperated run is judged by the twists it
was sent (``Episode.follow_commands``): a human's ``/human/cmd_vel``, or with ``--task-topic`` the leader robot's
``/leader/cmd_vel``, which the sim then only records (telemetry; the leader takes it itself).
Lockstep (default): publishes sensors stamped t_k, waits for a command stamped t_k from every agent,
then advances one control period, as fast as the agents answer. ``--realtime``: the same lockstep, paced
so that sim time never runs ahead of the wall clock (what a person at the keyboard needs); when the agents
are slower than real time the sim slips behind instead of stepping on stale commands, and the slip is
reported. ``--free-run``: advances on the wall clock whatever the agents do, a late command misses its
period and the servos hold the previous one (a timing stress test). Ends at the scenario's duration, on a
fall or on a lost grasp, and writes ``metrics.json`` (and ``timeseries.npz`` for the plots) into ``--out``.
With link faults (:mod:`coop_sim.network`) it sends each agent what its link delivers and awaits exactly the
answers the link lets through (each delivered bundle's, each held tick's), so the run equals the one-process run.
"""

from __future__ import annotations

import argparse
import functools
import math
import pathlib
import signal
import sys
import time

import numpy as np

from coop_control.constants import NS_PER_S
from coop_sim.episode import Episode
from coop_sim.episode_loop import AgentCommand, EpisodeLoop, stderr_line
from coop_sim.faults import FaultEvent
from coop_sim.scenario import ScenarioError, load_scenario

DROPOUT_GRACE_S = 0.15      # a dropped agent answers on /clock after its 100 ms stale limit; wait for it after this
SLIP_RESET_S = 0.1          # --realtime: behind the wall clock by more than this, re-anchor instead of catching up
RECORDER_SETTLE_S = 2.0     # after --wait-for-subscriber's node shows on every run topic, before the first tick


def sensor_stamp_ns(data) -> int:
    """The stamp (ns) of a :class:`coop_control.sensors.SensorData`."""
    return int(round(data.t_s * NS_PER_S))


class WallPacer:
    """Paces lockstep ticks to the wall clock: tick k is released no earlier than ``anchor + k * period``.

    A run that falls behind by more than ``slip_reset_s`` moves its anchor (the lost time is counted in
    ``slip_s``) rather than racing ahead to catch up, so the motion a person sees stays smooth.
    """

    def __init__(self, period_s: float, slip_reset_s: float = SLIP_RESET_S, clock=time.monotonic):
        self.period_s, self.slip_reset_s, self.clock = period_s, slip_reset_s, clock
        self.anchor_s: float | None = None
        self.slip_s = 0.0

    def release_time(self, k: int) -> float:
        """Wall time at which tick ``k`` may run; the first call anchors tick ``k`` at now."""
        now = self.clock()
        if self.anchor_s is None:
            self.anchor_s = now - k * self.period_s
        target = self.anchor_s + k * self.period_s
        if now - target > self.slip_reset_s:
            self.slip_s += now - target
            self.anchor_s += now - target
            target = now
        return target


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='sim_node',
        description='MuJoCo simulator node (robots, object, wrist F/T sensors, lockstep clock).',
    )
    p.add_argument('--scenario', default='s1', help='bundled scenario name (s1, ...) or a YAML path')
    p.add_argument('--out', type=pathlib.Path, default=None, help='directory for metrics.json and timeseries.npz')
    p.add_argument('--duration', type=float, default=None, help='override the scenario duration (s)')
    p.add_argument('--realtime', action='store_true',
                   help='lockstep paced to the wall clock: never ahead of real time, slips behind when the agents '
                        'are slower (a person at the keyboard drives it)')
    p.add_argument('--free-run', action='store_true',
                   help='advance on the wall clock without waiting: a command that misses its period is lost and '
                        'the servos hold the previous one (timing stress test)')
    p.add_argument('--startup-timeout', type=float, default=120.0,
                   help='wall seconds to wait for the first command of every agent (default 120)')
    p.add_argument('--command-timeout', type=float, default=2.0,
                   help='wall seconds without a command before an agent is declared unresponsive and its '
                        'servos hold the last command (default 2)')
    p.add_argument('--progress', type=float, default=1.0, help='print progress every N sim seconds (0: never)')
    p.add_argument('--task-topic', action='store_true',
                   help='the leader robot takes its task from /leader/cmd_vel (teleop): the sim records those twists '
                        '(telemetry, not control) and judges the run by them instead of the scenario profile')
    p.add_argument('--timing', type=pathlib.Path, default=None, metavar='FILE',
                   help='save the wall-time parts of every tick (publish, latency, conversion, control, idle; .npz) '
                        'to FILE at the end')
    p.add_argument('--wait-for-subscriber', metavar='NODE', default=None,
                   help='before the first tick, wait (up to --startup-timeout) until the node NODE (e.g. record) '
                        'subscribes to every topic of the run, so a recording starts at t = 0')
    return p


class RosTransport:
    """The sim's ROS node as the episode loop's transport: sensors out on topics, stamped commands back.

    Lockstep: publishes tick k's sensors and waits for every agent's command stamped t_k (a crashed agent is
    not waited for, nor, for ``DROPOUT_GRACE_S``, one whose sensors are dropped); ``--realtime`` paces the
    ticks with a :class:`WallPacer`; ``--free-run`` waits for nothing after the first tick. A fault event that
    stops an agent is published on that agent's ``fault`` topic (its node stops on it), as is a follower's block
    (its node tells its role).
    """

    def __init__(self, args: argparse.Namespace, world):
        import rclpy
        from geometry_msgs.msg import PoseStamped, Vector3Stamped
        from rosgraph_msgs.msg import Clock
        from std_msgs.msg import String

        from coop_msgs.msg import GaitState, JointCommand, SensorBundle
        from coop_ros.conversions import JointOrder
        from coop_ros.node_timing import NodeTiming
        from coop_ros.qos import CONTROL_QOS, TELEMETRY_QOS

        self.args, self.world = args, world
        self.node = rclpy.create_node('sim', start_parameter_services=False)
        # the agents' gait states (telemetry for the metrics) on a node of their own (the graph names it)
        self.telemetry_node = rclpy.create_node('sim_telemetry', start_parameter_services=False)
        self.timing = NodeTiming(args.timing)
        n = self.node
        self.clock_pub = n.create_publisher(Clock, '/clock', CONTROL_QOS)
        self.object_pub = n.create_publisher(PoseStamped, '/object/pose', TELEMETRY_QOS)
        self.pubs = {}
        self.commands: dict[str, tuple[int, AgentCommand]] = {}
        self._answers: dict[str, int] = {}     # how many commands with the latest stamp each agent sent
        self.episode: Episode | None = None
        self.crashed: set[str] = set()
        self.unresponsive: set[str] = set()
        self.order = JointOrder(world.robot_model.joint_names)
        self.rejected_commands = 0
        self.started_wall_s: float | None = None
        self.stop_reason: str | None = None
        self.stop = False
        self.pacer = WallPacer(world.control_period_s) if args.realtime else None
        self._sensors: dict = {}
        self._faults = None
        self._bundles = {agent: SensorBundle() for agent in world.agents}     # reused every tick
        for agent in world.agents:
            self.pubs[agent] = {
                'sensors': n.create_publisher(SensorBundle, f'/{agent}/sensors', CONTROL_QOS),
                'fault': n.create_publisher(String, f'/{agent}/fault', CONTROL_QOS),
                # ground truth no agent reads: the true w of eq. (1) (coop_sim.episode), beside the agent's w_hat
                'true_disturbance': n.create_publisher(Vector3Stamped, f'/{agent}/true_disturbance', TELEMETRY_QOS),
            }
            n.create_subscription(JointCommand, f'/{agent}/joint_command',
                                  functools.partial(self._on_command, agent), CONTROL_QOS)
            self.telemetry_node.create_subscription(GaitState, f'/{agent}/gait_state',
                                                    lambda msg, a=agent: self._on_gait(a, msg), TELEMETRY_QOS)
        self._clock_msg = Clock()
        if world.human is not None:       # a human leader follows its profile until a twist arrives
            from geometry_msgs.msg import Twist

            n.create_subscription(Twist, '/human/cmd_vel', self._on_human_twist, CONTROL_QOS)
        self.leader_twist = (0.0, 0.0, 0.0)     # the leader's --task-topic command (zero until one arrives)
        if args.task_topic and world.human is None:
            from geometry_msgs.msg import Twist

            self.telemetry_node.create_subscription(Twist, '/leader/cmd_vel', self._on_leader_twist, CONTROL_QOS)
        from coop_ros.wait_loop import WaitLoop

        self.loop = WaitLoop(self.node, self.telemetry_node)
        self._exchange_end_s: float | None = None
        self._publish_ms = self._conversion_ms = self._control_ms = 0.0     # this tick's, for the timing
        self._idle0_s = self._recorded_from_s = 0.0

    # ----------------------------------------------------------------------------- callbacks

    def _on_human_twist(self, msg) -> None:
        values = (msg.linear.x, msg.linear.y, msg.angular.z)
        if not all(math.isfinite(v) for v in values):
            self.rejected_commands += 1
            self.node.get_logger().warn('/human/cmd_vel: non-finite twist rejected', throttle_duration_sec=1.0)
            return
        self.world.set_human_twist(*values)

    def _on_leader_twist(self, msg) -> None:
        values = (msg.linear.x, msg.linear.y, msg.angular.z)
        if all(math.isfinite(v) for v in values):
            self.leader_twist = values

    def _on_command(self, agent: str, msg, msg_info: dict) -> None:
        from coop_control.wbc import ServoCommand
        from coop_ros.conversions import joint_command_arrays, time_to_ns

        self.timing.add_latency(msg_info)
        t0 = time.perf_counter()
        c = joint_command_arrays(msg, self.order)
        if c is None:
            self.rejected_commands += 1
            self.node.get_logger().warn(f'{agent}: malformed or non-finite joint command rejected',
                                        throttle_duration_sec=1.0)
            return
        servo = ServoCommand(self.world.robot_model.joint_names, c['position'], c['velocity'], c['effort'],
                             c['kp'], c['kd'])
        stamp_ns = time_to_ns(msg.header.stamp)
        previous = self.commands.get(agent)
        # answers with this stamp so far: an agent's held tick and the bundle stamped as it both answer with it
        self._answers[agent] = self._answers.get(agent, 0) + 1 if previous and previous[0] == stamp_ns else 1
        self.commands[agent] = (stamp_ns, AgentCommand(servo, bool(msg.open_hands), stamp_ns))
        self._conversion_ms += (time.perf_counter() - t0) * 1e3

    def _on_gait(self, agent: str, msg) -> None:
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        if self.episode is not None:
            self.episode.report(agent, t, (msg.mpc_solve_ms, msg.footstep_solve_ms, msg.wbc_solve_ms, msg.tick_ms),
                                (msg.delta_p.x, msg.delta_p.y), msg.status, msg.rejected_inputs,
                                msg.solver_failures,
                                (msg.com_acceleration_command.x, msg.com_acceleration_command.y),
                                (msg.zmp.x, msg.zmp.y), (msg.disturbance_estimate.x, msg.disturbance_estimate.y),
                                msg.mpc_state)

    # ----------------------------------------------------------------------------- publishing

    def publish_sensors(self, k: int, stamp_ns: int) -> None:
        """Tick ``k``'s clock and sensor bundles, and the object pose when subscribed (a resend repeats the same
        readings)."""
        from geometry_msgs.msg import PoseStamped

        from coop_ros.conversions import fill_sensor_bundle, ns_to_time

        t0 = time.perf_counter()
        publish_s = 0.0
        stamp = ns_to_time(stamp_ns)
        self._clock_msg.clock = stamp
        for agent, st in self._sensors.items():
            # stamped when measured (this tick, or earlier when delayed on the agent's link); tick: the period it
            # is delivered in (the agent's control timer, coop_ros.agent_node)
            fill_sensor_bundle(self._bundles[agent], sensor_stamp_ns(st), k, st)
        t1 = time.perf_counter()
        self.clock_pub.publish(self._clock_msg)     # first: a recorder logs the tick's messages at this sim time
        for agent in self._sensors:
            self.pubs[agent]['sensors'].publish(self._bundles[agent])
        publish_s += time.perf_counter() - t1
        if self.object_pub.get_subscription_count():
            pos, quat = self.world.object_pose()
            pose = PoseStamped()
            pose.header.stamp = stamp
            pose.header.frame_id = 'world'
            pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = (float(v) for v in pos)
            o = pose.pose.orientation
            o.w, o.x, o.y, o.z = (float(v) for v in quat)
            t2 = time.perf_counter()
            self.object_pub.publish(pose)
            publish_s += time.perf_counter() - t2
        self._publish_ms += publish_s * 1e3
        self._conversion_ms += (time.perf_counter() - t0 - publish_s) * 1e3

    def _publish_true_disturbance(self, stamp) -> None:
        """Each agent's true w (eq. 1) at this tick's record, on ``/<agent>/true_disturbance`` (x, y in m/s^2)."""
        from geometry_msgs.msg import Vector3Stamped

        if self.episode is None:
            return
        for agent in self.world.agents:
            pub = self.pubs[agent]['true_disturbance']
            records = len(self.episode.zmp_contact[agent])
            if not records or not pub.get_subscription_count():
                continue
            latest = self.episode.true_w_rows(agent, records - 1)[-1]
            if not np.all(np.isfinite(latest)):
                continue
            msg = Vector3Stamped()
            msg.header.stamp = stamp
            msg.header.frame_id = 'world'
            msg.vector.x, msg.vector.y = (float(v) for v in latest)
            pub.publish(msg)

    def run_topics(self) -> list[str]:
        topics = ['/clock', '/object/pose']
        for agent in self.world.agents:
            topics += [f'/{agent}/{name}' for name in ('sensors', 'joint_command', 'gait_state', 'footstep_plan')]
        return topics

    def wait_for_subscriber(self, node_name: str, timeout_s: float) -> bool:
        """Spin until ``node_name`` subscribes to every run topic; False on timeout (a warning, not an error)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            missing = [t for t in self.run_topics()
                       if not any(i.node_name == node_name for i in self.node.get_subscriptions_info_by_topic(t))]
            if not missing:
                # the graph shows the subscriptions before every other publisher has matched them: let the
                # agents see and match them too (DDS discovery is asynchronous, and takes longer on a loaded
                # machine), then start
                settle = time.monotonic() + RECORDER_SETTLE_S
                while time.monotonic() < settle:
                    self.loop.spin_once(0.05)
                return True
            self.loop.spin_once(0.05)
        self.node.get_logger().warn(f'{node_name} did not subscribe to {", ".join(missing)} within {timeout_s:.0f} s')
        return False

    # ----------------------------------------------------------------------------- the loop's transport

    def start(self, loop: EpisodeLoop) -> None:
        self.episode, self._faults, self._loop = loop.episode, loop.faults, loop
        if self.world.human is not None:          # a teleoperated human: judged by the twists it was sent
            self.episode.follow_commands('/human/cmd_vel', lambda: self.world.human.twist)
        elif self.args.task_topic:
            self.episode.follow_commands('/leader/cmd_vel', lambda: self.leader_twist)
        if self.args.wait_for_subscriber:
            self.wait_for_subscriber(self.args.wait_for_subscriber, self.args.startup_timeout)

    def fault(self, event: FaultEvent) -> None:
        from std_msgs.msg import String

        if event.crashes is not None:
            self.crashed.add(event.crashes)
            self.pubs[event.crashes]['fault'].publish(String(data=event.text()))
        if event.blocks is not None:
            self.pubs[event.blocks]['fault'].publish(String(data=event.text()))

    def _spin_until(self, wall_s: float) -> None:
        while (now := time.monotonic()) < wall_s and not self.stop:
            self.loop.spin_once(wall_s - now)

    def send(self, k: int, stamp_ns: int, sensors: dict) -> None:
        # the loop's own work since the last exchange (physics, end checks, sensors), then the episode's record
        self._control_ms = 0.0 if self._exchange_end_s is None else (time.perf_counter() - self._exchange_end_s) * 1e3
        self._publish_ms = self._conversion_ms = 0.0
        self._idle0_s = self.loop.idle_s
        if self.pacer is not None and k > 0:   # --realtime: tick k no earlier than its wall time (k = 0 waits below)
            self._spin_until(self.pacer.release_time(k))
        self._sensors = sensors
        self.publish_sensors(k, stamp_ns)
        self._recorded_from_s = time.perf_counter()

    def exchange(self, k: int, stamp_ns: int, sensors: dict) -> dict[str, AgentCommand] | None:
        from coop_ros.conversions import ns_to_time

        args = self.args
        timing = self.timing
        t0 = time.perf_counter()
        self._control_ms += (t0 - self._recorded_from_s) * 1e3       # the episode's record, while the agents compute
        self._publish_true_disturbance(ns_to_time(stamp_ns))
        self._publish_ms += (time.perf_counter() - t0) * 1e3
        if args.free_run and k > 0:      # the first tick waits for every agent's first command, as in lockstep
            self._spin_until(self.started_wall_s + k * self.world.control_period_s)
        else:
            self._wait_for_commands(k, stamp_ns)
            if self.started_wall_s is None:
                self.started_wall_s = time.monotonic()
        if k > 0:
            timing.add('control', self._control_ms)
            timing.add('publish', self._publish_ms)
            timing.add('conversion', self._conversion_ms)
            timing.add('idle', (self.loop.idle_s - self._idle0_s) * 1e3)
        self._exchange_end_s = time.perf_counter()
        if self.stop:
            return None
        return {a: command for a, (_, command) in self.commands.items()}

    def _wait_for_commands(self, k: int, stamp_ns: int) -> None:
        world = self.world
        wait_start = last_publish = time.monotonic()
        limit = self.args.startup_timeout if k == 0 else self.args.command_timeout
        # each agent answers the bundle it was sent (its own stamp: its link may delay it); one without sensors
        # (dropped, or lost on its link) answers on /clock only once its input is stale (100 ms, the agents'
        # contract): not awaited until then, awaited again after (lockstep keeps its timeline)
        expected = {}
        for a in world.agents:
            if a in self.crashed or a in self.unresponsive:
                continue
            network = self._loop.network
            held = network.held_now.get(a) if network is not None else None    # its control timer's held tick
            if a in self._sensors:
                own = sensor_stamp_ns(self._sensors[a])
                expected[a] = (own, 2 if held == own else 1)
            elif held is not None:
                expected[a] = (held, 1)
            elif network is None and self._loop.input_age_s(a, stamp_ns) >= DROPOUT_GRACE_S:
                expected[a] = (stamp_ns, 1)
        while not self.stop:
            waiting = [a for a, (stamp, n) in expected.items()
                       if a not in self.unresponsive
                       and (self.commands.get(a, (-1,))[0] != stamp or self._answers.get(a, 0) < n)]
            if not waiting:
                break
            self.loop.spin_once(0.01)
            now = time.monotonic()
            if now - last_publish > 0.5:        # discovery races: sensors are idempotent, resend
                self.publish_sensors(k, stamp_ns)
                last_publish = now
            if now - wait_start > limit:
                if k == 0:
                    self.stop_reason = f'no first command from {", ".join(waiting)} within {limit:.0f} s'
                    self.stop = True
                else:
                    self.node.get_logger().error(
                        f'{", ".join(waiting)}: no command for {limit} s; servos hold the last command')
                    self.unresponsive.update(waiting)

    def finish(self) -> dict:
        """Let the gait states still in flight arrive; the sim's own metrics; the tick timing saved, if asked."""
        self._spin_until(time.monotonic() + 0.2)
        self.timing.save()
        extra = {'unresponsive_agents': sorted(self.unresponsive), 'rejected_commands': self.rejected_commands}
        if self.pacer is not None:
            extra['realtime_slip_s'] = self.pacer.slip_s
        return extra

    def destroy(self) -> None:
        self.loop.destroy()
        self.node.destroy_node()
        self.telemetry_node.destroy_node()


def run(args: argparse.Namespace) -> int:
    import rclpy

    from coop_sim.coop_world import CoopWorld

    rclpy.init()
    scenario = load_scenario(args.scenario)
    world = CoopWorld(scenario)
    transport = RosTransport(args, world)
    signal.signal(signal.SIGTERM, lambda *_: setattr(transport, 'stop', True))
    signal.signal(signal.SIGINT, lambda *_: setattr(transport, 'stop', True))
    loop = EpisodeLoop(world, transport, args.duration, args.progress, stderr_line)
    try:
        metrics = loop.run(args.out)
        print(f'sim_node: {loop.episode.end_reason}; sim {world.time_s:.2f} s in {metrics["wall_time_s"]:.1f} s wall '
              f'(realtime factor {metrics["realtime_factor"]:.2f})', file=sys.stderr)
    finally:
        transport.destroy()
        rclpy.try_shutdown()
    return 0


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'sim_node: {exc}', file=sys.stderr)
        return 2
    if args.realtime and args.free_run:
        print('sim_node: --realtime and --free-run exclude each other', file=sys.stderr)
        return 2
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        print('sim_node: --duration must be a positive number of seconds', file=sys.stderr)
        return 2
    return run(args)


if __name__ == '__main__':
    sys.exit(main())
