"""teleop_node driven through a pseudo-terminal, and the ROS-free key logic it runs."""

from __future__ import annotations

import os
import select
import subprocess
import termios
import threading
import time

import pytest
import rclpy
from conftest import REPO_ROOT, spin_until

TELEOP_NODE = str(REPO_ROOT / 'ros2_ws' / 'install' / 'coop_leader' / 'lib' / 'coop_leader' / 'teleop_node')
TOPIC = '/teleop_test/cmd_vel'


def _vec(msg) -> tuple[float, float, float, float]:
    return (msg.linear.x, msg.linear.y, msg.linear.z, msg.angular.z)


def test_key_logic_follows_teleop_twist_keyboard():
    from coop_leader.teleop_keys import ZERO, TeleopParams, TeleopState, TwistCommand

    s = TeleopState(TeleopParams())
    assert s.press('i', 0.0).kind == 'move'
    assert s.command(0.1) == TwistCommand(linear_x=0.1)
    s.press('i', 0.4)  # key repeat keeps it alive
    assert s.command(0.8) == TwistCommand(linear_x=0.1)
    assert s.command(0.95) == ZERO  # 0.55 s after the last key
    s.press('J', 1.0)
    assert s.command(1.0) == TwistCommand(linear_y=0.1)
    s.press('o', 1.1)
    assert s.command(1.1) == TwistCommand(linear_x=0.1, angular_z=-0.15)
    s.press('q', 1.2)
    s.press('u', 1.2)
    assert s.command(1.2) == TwistCommand(linear_x=pytest.approx(0.11), angular_z=pytest.approx(0.165))
    assert s.press(' ', 1.3).kind == 'stop' and s.command(1.3) == ZERO
    for _ in range(50):
        s.press('w', 2.0)
    assert s.speed == pytest.approx(0.3) and s.turn == pytest.approx(0.165)  # capped at max_speed
    assert s.press('\x03', 2.0).kind == 'quit'


def test_teleop_over_a_pty_publishes_forward_then_zero_after_timeout(executor):
    from geometry_msgs.msg import Twist

    node = rclpy.create_node('teleop_listener', context=executor.context)
    executor.add_node(node)
    got: list[tuple[float, tuple]] = []
    node.create_subscription(Twist, TOPIC, lambda m: got.append((time.monotonic(), _vec(m))), 100)

    master, slave = os.openpty()
    screen = bytearray()

    def drain() -> None:
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:
                return
            if not chunk:
                return
            screen.extend(chunk)

    proc = subprocess.Popen(
        [TELEOP_NODE, '--key-timeout', '0.5', '--ros-args', '-r', f'cmd_vel:={TOPIC}'],
        stdin=slave, stdout=slave, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )
    reader = threading.Thread(target=drain, daemon=True)
    reader.start()
    try:
        spin_until(executor, lambda: bool(got), 20.0, 'the first (zero) Twist from teleop_node')
        assert got[-1][1] == (0.0, 0.0, 0.0, 0.0)

        pressed = time.monotonic()
        os.write(master, b'i')
        spin_until(executor, lambda: any(t > pressed and v != (0.0,) * 4 for t, v in got), 10.0, 'a forward Twist')
        # the node republishes zero until it reads the key: the release is the first zero after a forward
        started, forward = next((t, v) for t, v in got if t > pressed and v != (0.0,) * 4)
        assert forward == pytest.approx((0.1, 0.0, 0.0, 0.0))  # linear.x = speed (default 0.1 m/s)

        spin_until(executor, lambda: any(t > started and v == (0.0,) * 4 for t, v in got), 10.0, 'the release')
        released = next(t for t, v in got if t > started and v == (0.0,) * 4)
        assert 0.45 < released - pressed < 1.5, released - pressed
        moving = [v for t, v in got if started <= t < released]
        assert len(moving) >= 3 and all(v == forward for v in moving)  # republished until the timeout

        mark = time.monotonic()
        os.write(master, b'qL')  # speeds +10 %, then strafe right
        spin_until(executor, lambda: any(t > mark and v[1] != 0.0 for t, v in got), 10.0, 'a strafing Twist')
        strafe = next(v for t, v in got if t > mark and v[1] != 0.0)
        assert strafe == pytest.approx((0.0, -0.11, 0.0, 0.0))

        os.write(master, b'\x03')  # Ctrl-C arrives as a character in raw mode
        assert proc.wait(timeout=10) == 0, proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(slave)
        reader.join(timeout=2)
        os.close(master)
    for _ in range(20):
        executor.spin_once(timeout_sec=0.05)
    assert got[-1][1] == (0.0, 0.0, 0.0, 0.0)  # a zero command on exit
    text = screen.decode('utf-8', 'replace')
    assert 'u    i    o' in text and 'speed 0.100 m/s' in text and 'speed 0.110 m/s' in text


def _end(proc: subprocess.Popen, master: int, slave: int) -> None:
    """Kill a teleop_node still running, close its pseudo-terminal."""
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    os.close(slave)
    os.close(master)


def test_teleop_restores_the_terminal():
    """Raw mode is on while running and the saved settings are back after exit."""
    master, slave = os.openpty()
    saved = termios.tcgetattr(slave)
    proc = subprocess.Popen([TELEOP_NODE, '--ros-args', '-r', f'cmd_vel:={TOPIC}_restore'],
                            stdin=slave, stdout=slave, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 20
        raw = False
        while time.monotonic() < deadline and not raw:
            raw = not termios.tcgetattr(slave)[3] & termios.ICANON
            time.sleep(0.05)
        assert raw, 'teleop_node never put the terminal in raw mode'
        os.write(master, b'\x03')
        assert proc.wait(timeout=10) == 0
        assert termios.tcgetattr(slave) == saved
    finally:
        _end(proc, master, slave)


def _clock(t_s: float):
    from rosgraph_msgs.msg import Clock

    m = Clock()
    m.clock.sec, m.clock.nanosec = int(t_s), int(round((t_s % 1) * 1e9))
    return m


def _stamped(msg, t_s: float):
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t_s), int(round((t_s % 1) * 1e9))
    return msg


def _gait(t_s: float, status: int):
    from coop_msgs.msg import GaitState

    return _stamped(GaitState(status=status), t_s)


def _object(t_s: float, x_m: float):
    from geometry_msgs.msg import PoseStamped

    m = _stamped(PoseStamped(), t_s)
    m.pose.position.x = x_m
    m.pose.orientation.w = 1.0
    return m


def test_status_line_from_real_messages():
    from coop_leader.teleop_status import RunStatus
    from coop_msgs.msg import GaitState

    s = RunStatus()
    assert s.line(0.0) == 'waiting for the sim (/clock)'
    for k in range(21):                      # 2 s of wall clock at 0.8 x real time, the object at 0.1 m/s
        wall, sim = 0.1 * k, 0.08 * k
        s.take_clock(_clock(sim), wall)
        s.take_object_pose(_object(sim, 0.1 * sim))
        s.take_gait_state('leader', _gait(sim, GaitState.STATUS_OK))
        s.take_gait_state('follower', _gait(sim, GaitState.STATUS_HOLD))
    assert s.line(2.0) == 'sim 1.60 s  RTF 0.80 | leader walking | follower holding | object 0.100 m/s'
    s.take_gait_state('follower', _gait(1.6, GaitState.STATUS_LET_GO))
    s.take_gait_state('leader', _gait(1.6, GaitState.STATUS_FALLBACK))
    assert s.line(2.0) == 'sim 1.60 s  RTF 0.80 | leader walking (fallback) | follower let go | object 0.100 m/s'
    s.take_clock(_clock(3.0), 3.5)            # the follower's gait states stopped 1.4 s of sim time ago
    assert 'follower silent' in s.line(3.5)
    assert s.line(6.0).startswith('sim stopped at 3.00 s |')
    s.take_metrics({'end_reason': 'fall: follower', 'fallen': {'leader': False, 'follower': True}})
    assert s.line(6.0) == 'run ended at 3.00 s (fall: follower) | leader silent | follower fallen | object 0.100 m/s'


def test_teleop_status_line_shows_a_run_it_sees_over_a_pty(executor):
    """teleop_node's screen, with a stand-in sim publishing /clock, a gait state and the object pose."""
    from geometry_msgs.msg import PoseStamped
    from rosgraph_msgs.msg import Clock

    from coop_msgs.msg import GaitState

    node = rclpy.create_node('teleop_status_sim', context=executor.context)
    executor.add_node(node)
    pubs = {'clock': node.create_publisher(Clock, '/clock', 10),
            'object': node.create_publisher(PoseStamped, '/object/pose', 10),
            'gait': node.create_publisher(GaitState, '/follower/gait_state', 10)}
    master, slave = os.openpty()
    proc = subprocess.Popen([TELEOP_NODE, '--ros-args', '-r', f'cmd_vel:={TOPIC}_status'],
                            stdin=slave, stdout=slave, stderr=subprocess.PIPE, start_new_session=True)
    screen = bytearray()
    try:
        start = time.monotonic()
        k = 0
        lines: list[str] = []

        def shown() -> bool:          # a line with the follower's state and the object's speed (two samples)
            return any('follower holding' in line and 'object 0.0' in line for line in lines)

        while time.monotonic() - start < 20.0 and not shown():
            sim = 0.01 * k
            pubs['clock'].publish(_clock(sim))
            pubs['object'].publish(_object(sim, 0.05 * sim))
            pubs['gait'].publish(_gait(sim, GaitState.STATUS_HOLD))
            k += 1
            executor.spin_once(timeout_sec=0.01)
            while select.select([master], [], [], 0.0)[0]:
                screen.extend(os.read(master, 4096))
            lines = [chunk.split('\r')[0] for chunk in screen.decode('utf-8', 'replace').split('\x1b[K')]
        assert shown(), lines[-3:]
        line = next(line for line in lines if 'follower holding' in line and 'object 0.0' in line)
        assert line.startswith('sim ') and 'RTF ' in line, line       # the object at 0.05 m/s
        os.write(master, b'\x03')
        assert proc.wait(timeout=10) == 0
    finally:
        _end(proc, master, slave)
