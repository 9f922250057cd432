"""replay_node: replays an MCAP recording with its original timing and a /clock.

Messages are published raw (no deserialization) in file order, message i at wall time
``start + (log_time_i - log_time_0) / rate``. If the recording holds /clock (and it is selected),
those messages are republished; otherwise /clock is generated from the log times (at every
new log time and at ``--clock-hz`` during gaps), so ``use_sim_time`` nodes and plots run on it.

The file is checked first, in one sequential pass: a truncated or corrupted file is an error
naming the file and the byte offset (exit 2) unless ``--salvage``, which replays the valid prefix.
Topics whose type cannot be imported are skipped with one warning each.

    replay_node FILE [--rate R] [--loop] [--topics T ...] [--salvage]
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from dataclasses import dataclass

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock

from coop_ros import mcap_io

CLOCK_TOPIC = '/clock'


@dataclass(frozen=True)
class ReplayOptions:
    """Validated command line of replay_node."""

    path: str
    rate: float
    loop: bool
    topics: tuple[str, ...] | None
    salvage: bool
    clock: bool  # publish a /clock (recorded or generated)
    clock_hz: float  # generated /clock rate during gaps, wall Hz
    delay_s: float
    wait_for_subscribers_s: float
    queue_depth: int


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='replay_node',
        description='Replays an MCAP recording with its original timing (log times scaled by 1/rate) and /clock.',
        epilog='Exit status 2: missing, truncated or corrupted file (the message names the byte offset; '
        '--salvage replays the valid prefix instead), or bad arguments.',
    )
    p.add_argument('file', help='MCAP recording (e.g. written by record_node)')
    p.add_argument('--rate', type=float, default=1.0, help='playback speed factor (default 1.0; 5 = five times faster)')
    p.add_argument('--loop', action='store_true', help='start over at the end, until Ctrl-C')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='replay only these topics')
    p.add_argument('--salvage', action='store_true', help='replay the readable prefix of a truncated/corrupted file')
    p.add_argument('--no-clock', action='store_true', help='publish no /clock')
    p.add_argument('--clock-hz', type=float, default=100.0, help='generated /clock rate during gaps (default 100)')
    p.add_argument('--delay', type=float, default=0.0, metavar='S', help='wait S seconds after start-up')
    p.add_argument('--wait-for-subscribers', type=float, default=0.0, metavar='S',
                   help='wait up to S seconds until every replayed topic has a subscriber')
    p.add_argument('--queue-depth', type=int, default=100, help='publisher history depth')
    return p


def parse_options(argv: list[str] | None) -> ReplayOptions:
    """Parse and validate; exits 2 with a message on a bad argument, one line for a missing file."""
    parser = build_parser()
    a = parser.parse_args(argv)
    if not (a.rate > 0 and a.rate < float('inf')):
        parser.error(f'--rate must be a positive number, got {a.rate}')
    if not a.clock_hz > 0:
        parser.error(f'--clock-hz must be > 0, got {a.clock_hz}')
    if a.delay < 0 or a.wait_for_subscribers < 0:
        parser.error('--delay and --wait-for-subscribers must be >= 0')
    if a.queue_depth <= 0:
        parser.error(f'--queue-depth must be > 0, got {a.queue_depth}')
    problem = ('no such file' if not os.path.exists(a.file) else 'not a file' if not os.path.isfile(a.file)
               else 'cannot read (permission denied)' if not os.access(a.file, os.R_OK) else None)
    if problem:
        sys.exit(_error(f'{problem}: {a.file}'))
    topics = tuple(dict.fromkeys(a.topics)) if a.topics else None
    return ReplayOptions(a.file, a.rate, a.loop, topics, a.salvage, not a.no_clock, a.clock_hz, a.delay,
                         a.wait_for_subscribers, a.queue_depth)


def _clock_bytes(t_ns: int) -> bytes:
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
    return serialize_message(msg)


class ReplayNode(Node):
    """Publishers for the replayable topics; ``play`` publishes one pass of the recording."""

    def __init__(self, options: ReplayOptions, info: mcap_io.ScanResult, **kwargs) -> None:
        super().__init__('replay', **kwargs)
        self.options = options
        self.info = info
        self.publishers_by_topic: dict[str, object] = {}
        self.skipped: dict[str, str] = {}
        for topic, ti in sorted(info.topics.items()):
            if options.topics is not None and topic not in options.topics:
                continue
            if topic == CLOCK_TOPIC and not options.clock:
                continue
            try:
                cls = mcap_io.import_message_class(ti.type_name)
            except mcap_io.UnknownMessageType as exc:
                self.skipped[topic] = ti.type_name
                self.get_logger().warning(f'skipping topic {topic}: {exc}')
                continue
            self.publishers_by_topic[topic] = self.create_publisher(cls, topic, self._qos(ti.metadata))
        self.generate_clock = options.clock and CLOCK_TOPIC not in self.publishers_by_topic
        self.clock_pub = self.create_publisher(Clock, CLOCK_TOPIC, options.queue_depth) if self.generate_clock else None
        self.published = 0

    def _qos(self, metadata: dict[str, str]) -> QoSProfile:
        transient = metadata.get('durability') == 'transient_local'
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.options.queue_depth,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
        )

    def wait_for_subscribers(self, timeout_s: float, stop) -> None:
        pubs = list(self.publishers_by_topic.values()) + ([self.clock_pub] if self.clock_pub else [])
        deadline = time.monotonic() + timeout_s
        while not stop() and time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in pubs):
                return
            time.sleep(0.02)
        lonely = [p.topic_name for p in pubs if p.get_subscription_count() == 0]
        if lonely and not stop():
            self.get_logger().warning(f'no subscriber after {timeout_s} s on: {" ".join(lonely)}')

    def play(self, stop) -> None:
        """One pass over the file with the original timing scaled by 1/rate; returns early on stop()."""
        rate = self.options.rate
        clock_period = 1.0 / self.options.clock_hz
        start_wall = time.monotonic()
        t0: int | None = None
        last_clock: int | None = None
        for raw in mcap_io.iter_raw_messages(self.options.path, self.options.topics, salvage=self.options.salvage):
            pub = self.publishers_by_topic.get(raw.topic)
            if pub is None:
                continue
            if t0 is None:
                t0 = raw.log_time_ns
            target = start_wall + (raw.log_time_ns - t0) * 1e-9 / rate
            while not stop():
                now = time.monotonic()
                remaining = target - now
                if remaining <= 0:
                    break
                if self.clock_pub is not None:
                    t_now = t0 + int((now - start_wall) * rate * 1e9)
                    if last_clock is None or t_now > last_clock:
                        self.clock_pub.publish(_clock_bytes(t_now))
                        last_clock = t_now
                time.sleep(min(remaining, clock_period))
            if stop():
                return
            if self.clock_pub is not None and (last_clock is None or raw.log_time_ns > last_clock):
                self.clock_pub.publish(_clock_bytes(raw.log_time_ns))
                last_clock = raw.log_time_ns
            pub.publish(raw.data)
            self.published += 1

    def wait_for_acks(self, timeout_s: float) -> None:
        from rclpy.duration import Duration

        deadline = time.monotonic() + timeout_s
        pubs = list(self.publishers_by_topic.values()) + ([self.clock_pub] if self.clock_pub else [])
        for p in pubs:
            left = max(0.0, deadline - time.monotonic())
            p.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))


def _error(msg: str) -> int:
    print(f'replay_node: error: {msg}', file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    options = parse_options(remove_ros_args(['replay_node', *argv])[1:])
    try:
        info = mcap_io.scan(options.path, options.topics)
    except OSError as exc:
        return _error(f'cannot read {options.path}: {exc.strerror}')
    if info.error is not None:
        if not options.salvage:
            return _error(f'{info.error}. {info.message_count} messages are readable before it: '
                          'use --salvage to replay them')
        print(f'replay_node: warning: {info.error}; salvaging the {info.message_count} messages before it',
              file=sys.stderr)
    if options.topics is not None:
        absent = [t for t in options.topics if t not in info.topics]
        if absent:
            print(f'replay_node: warning: not in the recording: {" ".join(absent)}', file=sys.stderr)
    if info.message_count == 0:
        return _error(f'{options.path}: no messages to replay')

    stop = {'flag': False}

    def on_signal(_signum, _frame) -> None:
        stop['flag'] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    rclpy.init(args=['replay_node', *argv], signal_handler_options=SignalHandlerOptions.NO)
    node = ReplayNode(options, info)
    log = node.get_logger()
    try:
        if not node.publishers_by_topic:
            return _error(f'{options.path}: none of the recorded topics has an importable type')
        span_s = ((info.end_time_ns or 0) - (info.start_time_ns or 0)) * 1e-9
        log.info(f'replaying {options.path}: {info.message_count} messages, {span_s:.2f} s at rate {options.rate}'
                 f'{" (loop)" if options.loop else ""}; /clock: '
                 f'{"generated" if node.generate_clock else "recorded" if options.clock else "off"}')
        if options.delay_s:
            time.sleep(options.delay_s)
        if options.wait_for_subscribers_s:
            node.wait_for_subscribers(options.wait_for_subscribers_s, lambda: stop['flag'])
        started = time.monotonic()
        while not stop['flag']:
            node.play(lambda: stop['flag'])
            if not options.loop:
                break
        node.wait_for_acks(2.0)
        print(f'replay_node: published {node.published} messages in {time.monotonic() - started:.2f} s',
              file=sys.stderr)
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    sys.exit(main())
