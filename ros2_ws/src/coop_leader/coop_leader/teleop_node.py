"""teleop_node: keyboard teleoperation publishing geometry_msgs/Twist on ``cmd_vel``.

Follows the ROS teleop_twist_keyboard convention (see ``coop_leader.teleop_keys``), reading keys
in raw mode from the terminal on stdin (restored on exit). The current command is republished at
``repeat_rate`` Hz and falls back to zero ``key_timeout`` s after the last key (key repeat keeps
a held key alive). ``cmd_vel`` is relative: remap it, e.g. ``--ros-args -r cmd_vel:=/leader/cmd_vel``,
or give ``--topic``. Below the keys a status line shows the run being driven twice a second
(:mod:`coop_leader.teleop_status`: sim time, real-time factor, each robot's state, the object's speed), from
``/clock``, ``/<agent>/gait_state`` and ``/object/pose``, each sampled (the latest message only, best effort:
never acknowledged), and once the clock stops from ``--run-metrics`` (the run's ``metrics.json``: how it ended,
who fell); ``--no-status`` subscribes to nothing.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import select
import signal
import sys
import termios
import time
import tty

from coop_leader.teleop_keys import HELP, TeleopParams, TeleopState, TwistCommand
from coop_leader.teleop_status import RunStatus

STATUS_PERIOD_S = 0.5       # the status line is redrawn this often


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog='teleop_node',
        description='Keyboard teleoperation publishing geometry_msgs/Twist (teleop_twist_keyboard keys). '
        'Defaults are for carrying an object with two humanoids (0.1 m/s, 0.15 rad/s), not for a mobile '
        'base (teleop_twist_keyboard: 0.5 m/s, 1.0 rad/s).',
        epilog='Each option is also a ROS parameter (speed, turn, key_timeout, repeat_rate, max_speed, max_turn; '
        '--ros-args -p speed:=0.05 overrides). Remap the topic with --ros-args -r cmd_vel:=/leader/cmd_vel. '
        'Needs an interactive terminal on stdin.',
    )
    p.add_argument('--topic', default='cmd_vel', help='output topic (default: cmd_vel, remappable)')
    p.add_argument('--speed', type=float, default=0.1, help='linear speed, m/s (default 0.1)')
    p.add_argument('--turn', type=float, default=0.15, help='yaw rate, rad/s (default 0.15)')
    p.add_argument('--max-speed', type=float, default=0.3, help='cap for q/w scaling, m/s (default 0.3)')
    p.add_argument('--max-turn', type=float, default=0.5, help='cap for q/e scaling, rad/s (default 0.5)')
    p.add_argument('--key-timeout', type=float, default=0.5,
                   help='zero command this long after the last key, s (default 0.5; 0: never)')
    p.add_argument('--repeat-rate', type=float, default=10.0,
                   help='republish the current command at this rate, Hz (default 10; 0: only on change)')
    p.add_argument('--no-status', action='store_true',
                   help='no live status line (sim time, real-time factor, robot states, object speed)')
    p.add_argument('--run-metrics', type=pathlib.Path, default=None,
                   help="the run's metrics.json: read once the sim's clock stops, for how the run ended")
    p.add_argument('--check', action='store_true', help='validate the options and the terminal, then exit')
    return p


def _params_from(args: argparse.Namespace) -> TeleopParams:
    return TeleopParams(args.speed, args.turn, args.key_timeout, args.max_speed, args.max_turn)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    import rclpy
    from rclpy.utilities import remove_ros_args

    parser = build_parser()
    args = parser.parse_args(remove_ros_args(['teleop_node', *argv])[1:])
    try:
        _params_from(args)
    except ValueError as exc:
        parser.error(str(exc))
    if args.repeat_rate < 0:
        parser.error(f'--repeat-rate must be >= 0, got {args.repeat_rate}')
    if not args.topic or ' ' in args.topic:
        parser.error(f'--topic: not a topic name: {args.topic!r}')
    fd = sys.stdin.fileno()
    if not os.isatty(fd):
        parser.error('stdin is not a terminal: run teleop_node in an interactive terminal')
    if args.check:
        return 0

    from geometry_msgs.msg import Twist
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(args=['teleop_node', *argv], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('teleop')
    try:
        p = {name: node.declare_parameter(name, value).value for name, value in (
            ('speed', args.speed), ('turn', args.turn), ('key_timeout', args.key_timeout),
            ('repeat_rate', args.repeat_rate), ('max_speed', args.max_speed), ('max_turn', args.max_turn))}
        try:
            state = TeleopState(TeleopParams(p['speed'], p['turn'], p['key_timeout'], p['max_speed'], p['max_turn']))
        except ValueError as exc:
            print(f'teleop_node: error: {exc}', file=sys.stderr)
            return 2
        pub = node.create_publisher(Twist, args.topic, 10)

        def publish(cmd: TwistCommand) -> None:
            msg = Twist()
            msg.linear.x, msg.linear.y, msg.linear.z = cmd.linear_x, cmd.linear_y, cmd.linear_z
            msg.angular.z = cmd.angular_z
            pub.publish(msg)

        status = None if args.no_status else subscribe_status(node)
        rc = _run(fd, state, publish, pub.topic_name, float(p['repeat_rate']), node, status, args.run_metrics)
        from rclpy.duration import Duration

        pub.wait_for_all_acked(Duration(seconds=1.0))     # the last (zero) command reaches its readers
        return rc
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def subscribe_status(node, agents: tuple[str, ...] = ('leader', 'follower')) -> RunStatus:
    """A :class:`RunStatus` fed by sampled subscriptions of ``node`` to the run's clock, gait states and object
    pose."""
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock

    from coop_msgs.msg import GaitState
    from coop_ros.qos import SAMPLED_QOS

    status = RunStatus(agents)
    node.create_subscription(Clock, '/clock', lambda m: status.take_clock(m, time.monotonic()), SAMPLED_QOS)
    node.create_subscription(PoseStamped, '/object/pose', status.take_object_pose, SAMPLED_QOS)
    for a in agents:
        node.create_subscription(GaitState, f'/{a}/gait_state', lambda m, a=a: status.take_gait_state(a, m),
                                 SAMPLED_QOS)
    return status


def _write(text: str) -> None:
    sys.stdout.write(text.replace('\r\n', '\n').replace('\n', '\r\n'))
    sys.stdout.flush()


def _read_end(status: RunStatus, metrics_path: pathlib.Path | None, since_s: float) -> None:
    """Once the clock has stopped: the run's metrics.json, when written after ``since_s`` (wall, epoch)."""
    if metrics_path is None or status.end_reason is not None or not metrics_path.exists():
        return
    try:
        if metrics_path.stat().st_mtime >= since_s:
            status.take_metrics(json.loads(metrics_path.read_text()))
    except (OSError, ValueError):
        pass                 # being written: read it at the next refresh


def _run(fd: int, state: TeleopState, publish, topic: str, repeat_rate: float, node,
         status: RunStatus | None = None, metrics_path: pathlib.Path | None = None) -> int:
    """Raw-mode key loop, with ``status``'s line redrawn in place every ``STATUS_PERIOD_S``; the terminal settings
    are restored whatever happens."""
    import rclpy

    stop = {'flag': False}

    def on_signal(_signum, _frame) -> None:
        stop['flag'] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    saved = termios.tcgetattr(fd)
    period = 1.0 / repeat_rate if repeat_rate > 0 else None
    last_sent: TwistCommand | None = None
    next_repeat = next_status = time.monotonic()
    started_s = time.time()
    subscriptions = len(list(node.subscriptions))
    try:
        tty.setraw(fd)
        _write(HELP.format(topic=topic, timeout=state.params.key_timeout_s) + '\n' + state.status() + '\n')
        while not stop['flag'] and rclpy.ok(context=node.context):
            now = time.monotonic()
            waits = [0.1] if status is None else [0.1, next_status - now]
            deadline = state.release_deadline()
            if deadline is not None:
                waits.append(deadline - now + 1e-3)
            if period is not None:
                waits.append(next_repeat - now)
            ready, _, _ = select.select([fd], [], [], max(0.0, min(waits)))
            now = time.monotonic()
            pressed = False
            if ready:
                data = os.read(fd, 64)
                if not data:  # terminal closed
                    break
                for key in data.decode('utf-8', 'ignore'):
                    result = state.press(key, now)
                    if result.kind == 'quit':
                        stop['flag'] = True
                        break
                    if result.kind == 'speed':
                        _write('\r\x1b[K' + state.status() + '\n')
                    pressed = True
            cmd = state.command(now)
            due = period is not None and now >= next_repeat
            if pressed or due or cmd != last_sent:
                publish(cmd)
                last_sent = cmd
                if period is not None:
                    next_repeat = now + period
            rclpy.spin_once(node, timeout_sec=0.0)
            if status is not None and now >= next_status:
                for _ in range(subscriptions):       # the latest of each sampled stream
                    rclpy.spin_once(node, timeout_sec=0.0)
                if status.stopped(time.monotonic()):
                    _read_end(status, metrics_path, started_s)
                _write('\r\x1b[K' + status.line(time.monotonic()))
                next_status = now + STATUS_PERIOD_S
        publish(TwistCommand())
        return 0
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)
        _write('\n')


if __name__ == '__main__':
    sys.exit(main())
