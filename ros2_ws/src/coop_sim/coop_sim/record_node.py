"""record_node: records ROS 2 topics to an MCAP file (ros2 profile, ros2msg schemas, zstd chunks).

Thin node over :mod:`coop_ros.mcap_io`: raw (still serialized) subscriptions, one per topic,
discovered periodically from the graph, served by a :class:`coop_ros.wait_loop.WaitLoop` (no executor: the
recorder shares the machine's cores with the run it records); each message is written as is, so recording
costs no deserialization. Log times come from ``/clock`` when the graph has a sim clock (``--clock auto``),
else from the wall clock; publish times are always the wall-clock receive times. SIGINT, SIGTERM
or ``--duration`` end the recording and finalise the file (summary and indexes written). ``--attach``
puts files into the recording (MCAP attachments, e.g. the run's scenario: ``scenario.yaml=PATH``).

A sensor bundle (``coop_msgs/SensorBundle`` on ``/<agent>/sensors``, the agents' one control message a tick) is
recorded as is and also rebuilt here, off the sim's loop, into the standard topics of that agent
(``joint_states``, ``odom``, ``wrench/left``, ``wrench/right``, ``sole_wrench/left``, ``sole_wrench/right``:
:func:`coop_ros.conversions.standard_sensor_cdr`, the bytes of :func:`~coop_ros.conversions.standard_sensor_msgs`
written from the bundle's bytes, joint names from ``--robot``), one message each per bundle, so that a recording
holds every tick of them.

``--scene SCENARIO`` adds the ``/scene`` topic (:mod:`coop_sim.scene`: robots, object, obstacles, footstep
plans, CoM and ZMP as markers, 25 Hz of sim time) made here from the recorded topics, off the sim's loop.
``--live`` also serves every recorded topic and the scene over the Foxglove WebSocket protocol while the
run goes (:mod:`coop_sim.live_view`, localhost, ``--live-port``).

    record_node OUT.mcap [--topics T ...] [--duration S] [--clock auto|sim|wall] [--attach [NAME=]FILE ...]
                         [--force]
                         [--scene SCENARIO] [--live [--live-host H] [--live-port P]]
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import time
from dataclasses import dataclass

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from coop_ros import mcap_io
from coop_ros.conversions import SENSOR_BUNDLE_TYPE, STANDARD_SENSOR_TOPICS, standard_sensor_cdr
from coop_ros.wait_loop import WaitLoop
from coop_sim import live_view

CLOCK_TOPIC = '/clock'
DEFAULT_EXCLUDE = ('/rosout', '/parameter_events')
ATTACHMENT_MEDIA_TYPES = {'.yaml': 'application/yaml', '.yml': 'application/yaml', '.json': 'application/json'}


@dataclass(frozen=True)
class RecordOptions:
    """Validated command line of record_node."""

    output: str
    topics: tuple[str, ...] | None  # None: every topic in the graph (minus ``exclude``)
    exclude: tuple[str, ...]  # regular expressions, full match
    duration_s: float | None  # wall seconds; None: until SIGINT/SIGTERM
    clock: str  # auto | sim | wall
    chunk_size_bytes: int
    compression: str
    discovery_period_s: float
    flush_interval_s: float
    queue_depth: int
    attachments: tuple[tuple[str, str], ...] = ()  # (name in the recording, file)
    scene: str | None = None          # scenario (bundled name or YAML path) whose world the scene draws
    live: bool = False
    live_host: str = live_view.DEFAULT_HOST
    live_port: int = live_view.DEFAULT_PORT
    robot: str = 'g1'                 # the robot model whose joint names label the rebuilt joint_states


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='record_node',
        description='Records chosen topics to an MCAP file (ros2 profile, ros2msg schemas, zstd chunks). '
        'Stop with Ctrl-C / SIGTERM or --duration; the file is finalised either way.',
        epilog='Log times: with --clock auto, sim time from /clock when a /clock publisher exists '
        '(messages before the first /clock are dropped), else wall time. Publish times: wall-clock receive time.',
    )
    p.add_argument('output', help='MCAP file to write (must not exist unless --force)')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='topics to record (default: all, discovered '
                   'from the graph, except /rosout and /parameter_events)')
    p.add_argument('--exclude', nargs='+', default=[], metavar='REGEX', help='topics to leave out (full match)')
    p.add_argument('--duration', type=float, metavar='S', help='stop after S wall-clock seconds')
    p.add_argument('--clock', choices=('auto', 'sim', 'wall'), default='auto', help='source of log times')
    p.add_argument('--chunk-size', type=int, default=mcap_io.DEFAULT_CHUNK_SIZE_BYTES, metavar='BYTES',
                   help='uncompressed chunk size (default %(default)s)')
    p.add_argument('--compression', choices=('zstd', 'lz4', 'none'), default='zstd')
    p.add_argument('--discovery-period', type=float, default=0.25, metavar='S',
                   help='graph polling period for new topics (default %(default)s s)')
    p.add_argument('--flush-interval', type=float, default=1.0, metavar='S',
                   help='close a chunk at least every S wall seconds, bounding what a crash loses; 0: off')
    p.add_argument('--queue-depth', type=int, default=1000, help='subscription history depth')
    p.add_argument('--attach', nargs='+', default=[], metavar='[NAME=]FILE',
                   help='files to put into the recording as attachments (NAME: the file name by default)')
    p.add_argument('--robot', default='g1', help='robot model naming the joints of the joint_states rebuilt from '
                   'sensor bundles (default g1)')
    p.add_argument('-f', '--force', action='store_true', help='overwrite OUTPUT if it exists')
    p.add_argument('--scene', metavar='SCENARIO', help='also record /scene (3D markers of the run, 25 Hz of sim '
                   "time) drawn with this scenario's world (bundled name such as s1, or a YAML path)")
    p.add_argument('--live', action='store_true', help='serve the recorded topics (and /scene) live over the '
                   'Foxglove WebSocket protocol')
    p.add_argument('--live-host', default=live_view.DEFAULT_HOST, help='address the live view listens on '
                   '(default %(default)s: this machine only)')
    p.add_argument('--live-port', type=int, default=live_view.DEFAULT_PORT,
                   help='port of the live view (default %(default)s; 0: any free port, printed)')
    return p


def parse_options(argv: list[str] | None) -> RecordOptions:
    """Parse and validate; argparse exits 2 with a message on any bad argument."""
    parser = build_parser()
    a = parser.parse_args(argv)
    out = os.path.abspath(a.output)
    if os.path.isdir(out):
        parser.error(f'output {a.output!r} is a directory; give a file name such as run.mcap')
    if not os.path.isdir(os.path.dirname(out)):
        parser.error(f'output directory {os.path.dirname(out)!r} does not exist')
    if os.path.exists(out) and not a.force:
        parser.error(f'output {a.output!r} exists (use --force to overwrite)')
    if a.duration is not None and not a.duration > 0:
        parser.error(f'--duration must be > 0, got {a.duration}')
    if a.chunk_size <= 0:
        parser.error(f'--chunk-size must be > 0, got {a.chunk_size}')
    if not a.discovery_period > 0:
        parser.error(f'--discovery-period must be > 0, got {a.discovery_period}')
    if a.flush_interval < 0:
        parser.error(f'--flush-interval must be >= 0, got {a.flush_interval}')
    if a.queue_depth <= 0:
        parser.error(f'--queue-depth must be > 0, got {a.queue_depth}')
    for rx in a.exclude:
        try:
            re.compile(rx)
        except re.error as exc:
            parser.error(f'--exclude {rx!r}: {exc}')
    from coop_control.robot_model import ROBOT_SPECS

    if a.robot not in ROBOT_SPECS:
        parser.error(f'--robot {a.robot!r}: unknown robot (known: {", ".join(ROBOT_SPECS)})')
    if not 0 <= a.live_port <= 65535:
        parser.error(f'--live-port must be in 0..65535, got {a.live_port}')
    if a.scene is not None:
        from coop_sim.scenario import ScenarioError, load_scenario

        try:
            load_scenario(a.scene)
        except ScenarioError as exc:
            parser.error(f'--scene: {exc}')
    topics = None
    if a.topics:
        bad = [t for t in a.topics if not t.startswith('/') or ' ' in t]
        if bad:
            parser.error(f'topics must be absolute names such as /leader/odom: {bad}')
        topics = tuple(dict.fromkeys(a.topics))
    attachments = []
    for item in a.attach:
        name, _, path = item.partition('=') if '=' in item else (os.path.basename(item), '', item)
        if not name or not os.path.isfile(path) or not os.access(path, os.R_OK):
            parser.error(f'--attach {item!r}: not a readable file (or an empty name)')
        attachments.append((name, path))
    return RecordOptions(out, topics, tuple(a.exclude), a.duration, a.clock, a.chunk_size, a.compression,
                         a.discovery_period, a.flush_interval, a.queue_depth, tuple(attachments), a.scene, a.live,
                         a.live_host, a.live_port, a.robot)


def wanted(topic: str, options: RecordOptions) -> bool:
    """Whether ``topic`` is to be recorded under ``options``."""
    if any(re.fullmatch(rx, topic) for rx in options.exclude):
        return False
    if options.topics is not None:
        return topic in options.topics
    hidden = any(part.startswith('_') for part in topic.split('/'))
    return not hidden and topic not in DEFAULT_EXCLUDE


def _policy_name(policy: object) -> str:
    return getattr(policy, 'name', str(policy)).lower()


class RecordNode(Node):
    """Subscribes (raw) to the selected topics as they appear and writes them to a RecordingWriter; with a
    scene sampler, also the scenes it makes from them; with a live view, sends everything written there too."""

    def __init__(self, options: RecordOptions, writer: mcap_io.RecordingWriter, scene=None,
                 live: live_view.LiveView | None = None, **kwargs) -> None:
        super().__init__('record', **kwargs)
        self.options = options
        self.writer = writer
        self.scene, self.live = scene, live
        self._scene_channel: int | None = None
        if scene is not None:
            from coop_sim.scene import SCENE_TOPIC, SCENE_TYPE

            self._scene_channel = writer.add_topic(SCENE_TOPIC, SCENE_TYPE)
            if live is not None:
                live.add_topic(SCENE_TOPIC, SCENE_TYPE)
        self.sim_time_ns: int | None = None
        self.mode: str | None = None if options.clock == 'auto' else options.clock
        self.dropped_before_clock = 0
        self._topic_subs: dict[str, object] = {}
        self._skipped: set[str] = set()
        self._joint_names: tuple[str, ...] | None = None
        self._qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=options.queue_depth,
            reliability=ReliabilityPolicy.BEST_AVAILABLE,
            durability=DurabilityPolicy.BEST_AVAILABLE,
        )
        self.discover()

    # -- graph -------------------------------------------------------------------------------
    def discover(self) -> bool:
        """Subscribe to every newly seen selected topic (and /clock, for the log times); whether any was new."""
        before = len(self._topic_subs)
        # /clock first: on a tie in one executor wait, its callback then runs before the data's.
        graph = sorted(self.get_topic_names_and_types(), key=lambda item: item[0] != CLOCK_TOPIC)
        for topic, types in graph:
            if topic in self._topic_subs or topic in self._skipped:
                continue
            if not self.get_publishers_info_by_topic(topic):
                # only subscribers so far (an agent waiting for the sim): a BEST_AVAILABLE subscription made now
                # would pick transient-local durability and never match the volatile publisher to come
                continue
            record = wanted(topic, self.options)
            track_clock = topic == CLOCK_TOPIC and self.mode != 'wall'
            drawn = self.scene is not None and topic in self.scene.topics
            if not (record or track_clock or drawn):
                continue
            type_name = types[0]
            if len(types) > 1:
                self.get_logger().warning(f'{topic} has several types {types}; recording it as {type_name}')
            try:
                msg_class = mcap_io.import_message_class(type_name)
                channel = self.writer.add_topic(topic, type_name, self._offered_qos(topic)) if record else None
                if record and self.live is not None:
                    self.live.add_topic(topic, type_name)
            except (mcap_io.UnknownMessageType, ValueError) as exc:
                self._skipped.add(topic)
                self.get_logger().warning(f'not recording {topic}: {exc}')
                continue
            if topic == CLOCK_TOPIC:
                callback = self._clock_callback(channel)
            elif type_name == SENSOR_BUNDLE_TYPE and record:
                callback = self._bundle_callback(channel, topic)
            else:
                callback = self._message_callback(channel, topic if drawn else None)
            self._topic_subs[topic] = self.create_subscription(msg_class, topic, callback, self._qos, raw=True)
            if record:
                self.get_logger().info(f'recording {topic} [{type_name}]')
        return len(self._topic_subs) != before

    def _offered_qos(self, topic: str) -> dict[str, str]:
        infos = self.get_publishers_info_by_topic(topic)
        if not infos:
            return {}
        rel = {_policy_name(i.qos_profile.reliability) for i in infos}
        dur = {_policy_name(i.qos_profile.durability) for i in infos}
        return {
            'reliability': 'reliable' if rel == {'reliable'} else 'best_effort',
            'durability': 'transient_local' if dur == {'transient_local'} else 'volatile',
        }

    def missing_topics(self) -> list[str]:
        """Requested topics never seen in the graph."""
        return [t for t in (self.options.topics or ()) if t not in self._topic_subs and t not in self._skipped]

    # -- time --------------------------------------------------------------------------------
    def _decide_mode(self) -> str:
        if self.mode is None:
            has_clock = self.sim_time_ns is not None or bool(self.get_publishers_info_by_topic(CLOCK_TOPIC))
            self.mode = 'sim' if has_clock else 'wall'
            self.get_logger().info(f'log times from the {"sim clock (/clock)" if has_clock else "wall clock"}')
        return self.mode

    def log_time_ns(self) -> int | None:
        if self._decide_mode() == 'wall':
            return time.time_ns()
        return self.sim_time_ns

    # -- callbacks ---------------------------------------------------------------------------
    def _message_callback(self, channel: int | None, scene_topic: str | None):
        def callback(data: bytes) -> None:
            if channel is not None:
                t = self.log_time_ns()
                if t is None:
                    self.dropped_before_clock += 1
                else:
                    self._write(channel, data, t)
            if scene_topic is not None:
                for stamp_ns, scene in self.scene.add(scene_topic, data):
                    self._write(self._scene_channel, scene, stamp_ns)

        return callback

    def _bundle_callback(self, channel: int, topic: str):
        """Records the bundle and the standard topics rebuilt from it (those selected), feeding the scene with them."""
        namespace = topic.rsplit('/', 1)[0]
        derived = {}
        for rel, type_name in STANDARD_SENSOR_TOPICS.items():
            name = f'{namespace}/{rel}'
            if not wanted(name, self.options):
                continue
            derived[rel] = (self.writer.add_topic(name, type_name, self._offered_qos(topic)),
                            name if self.scene is not None and name in self.scene.topics else None)
            if self.live is not None:
                self.live.add_topic(name, type_name)
            self.get_logger().info(f'recording {name} [{type_name}] (from {topic})')
        plain = self._message_callback(channel, None)

        def callback(data: bytes) -> None:
            plain(data)
            t = self.log_time_ns()
            if t is None or not derived:
                return
            if self._joint_names is None:
                from coop_control.robot_model import load_robot

                self._joint_names = tuple(load_robot(self.options.robot).joint_names)
            for rel, raw in standard_sensor_cdr(namespace.strip('/'), data, self._joint_names):
                if rel not in derived:
                    continue
                derived_channel, scene_topic = derived[rel]
                self._write(derived_channel, raw, t)
                if scene_topic is not None:
                    for stamp_ns, scene in self.scene.add(scene_topic, raw):
                        self._write(self._scene_channel, scene, stamp_ns)

        return callback

    def _write(self, channel: int, data: bytes, log_time_ns: int) -> None:
        self.writer.write(channel, data, log_time_ns, time.time_ns())
        if self.live is not None:
            self.live.log(self.writer.topic(channel), data, log_time_ns)

    def _clock_callback(self, channel: int | None):
        def callback(data: bytes) -> None:
            stamp = deserialize_message(data, Clock).clock
            self.sim_time_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
            if channel is not None:
                t = self.log_time_ns()
                self._write(channel, data, t if t is not None else self.sim_time_ns)

        return callback


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    options = parse_options(remove_ros_args(['record_node', *argv])[1:])
    stop = {'reason': ''}

    def on_signal(signum, _frame) -> None:
        stop['reason'] = signal.Signals(signum).name

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rclpy.init(args=['record_node', *argv], signal_handler_options=SignalHandlerOptions.NO)
    scene, live = None, None
    if options.live:
        try:
            live = live_view.LiveView(options.live_host, options.live_port)
        except live_view.LiveViewError as exc:
            print(f'record_node: error: {exc}', file=sys.stderr)
            rclpy.shutdown()
            return 2
        print(f'record_node: live view on {live.url} (Foxglove: Open connection, Foxglove WebSocket)', file=sys.stderr,
              flush=True)
    try:
        writer = mcap_io.RecordingWriter(options.output, options.chunk_size_bytes, options.compression)
        for name, path in options.attachments:
            with open(path, 'rb') as f:
                writer.attach(name, f.read(), ATTACHMENT_MEDIA_TYPES.get(os.path.splitext(name)[1],
                                                                      'application/octet-stream'))
    except OSError as exc:
        print(f'record_node: error: cannot write {options.output}: {exc.strerror}', file=sys.stderr)
        if live is not None:
            live.close()
        rclpy.shutdown()
        return 2
    if options.scene is not None:
        from coop_sim.scenario import load_scenario
        from coop_sim.scene import SceneModel, SceneSampler

        scene = SceneSampler(SceneModel(load_scenario(options.scene)))
    node = RecordNode(options, writer, scene, live)
    loop = WaitLoop(node)
    log = node.get_logger()
    log.info(f'recording to {options.output} (clock: {options.clock}); Ctrl-C to stop')
    deadline = None if options.duration_s is None else time.monotonic() + options.duration_s
    next_discovery_s = time.monotonic() + options.discovery_period_s     # the node discovered once already
    next_flush_s = time.monotonic() + options.flush_interval_s
    try:
        while not stop['reason']:
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                stop['reason'] = 'duration'
                break
            if now >= next_discovery_s:
                if node.discover():
                    loop.refresh()
                next_discovery_s = now + options.discovery_period_s
            if options.flush_interval_s > 0 and now >= next_flush_s:
                writer.flush()
                next_flush_s = now + options.flush_interval_s
            loop.spin_once(min(0.05, max(0.0, next_discovery_s - time.monotonic())))
        for _ in range(200):  # drain what is queued or still in flight (until 50 ms bring nothing)
            if not loop.spin_once(0.05):
                break
    finally:
        writer.close()
        if live is not None:
            live.close()
        counts = dict(writer.message_counts)
        missing = node.missing_topics()
        dropped = node.dropped_before_clock
        loop.destroy()
        node.destroy_node()
        rclpy.try_shutdown()
    total = sum(counts.values())
    print(f'record_node: stopped ({stop["reason"]}); wrote {total} messages on {len(counts)} topics to '
          f'{options.output}', file=sys.stderr)
    for topic, n in sorted(counts.items()):
        print(f'  {topic}: {n}', file=sys.stderr)
    if dropped:
        print(f'record_node: dropped {dropped} messages received before the first /clock', file=sys.stderr)
    if missing:
        print(f'record_node: warning: never seen: {" ".join(missing)}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
