"""teleop_node driven through a pseudo-terminal, and the ROS-free key logic it runs."""

from __future__ import annotations

import os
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
        forward = next(v for t, v in got if t > pressed and v != (0.0,) * 4)
        assert forward == pytest.approx((0.1, 0.0, 0.0, 0.0))  # linear.x = speed (default 0.1 m/s)

        spin_until(executor, lambda: any(t > pressed and v == (0.0,) * 4 for t, v in got), 10.0, 'the release')
        released = next(t for t, v in got if t > pressed and v == (0.0,) * 4)
        assert 0.45 < released - pressed < 1.5, released - pressed
        moving = [v for t, v in got if pressed < t < released]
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
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        os.close(slave)
        os.close(master)
