"""MCAP record and replay with real nodes and processes: record_node, replay_node, coop_ros.mcap_io.

A synthetic lockstep-like run (this process publishes /clock then six topics of five types stamped
with the sim time) is recorded once per module; the tests replay it, truncate it, corrupt it.
"""

from __future__ import annotations

import pathlib
import signal
import statistics
import subprocess
import time

import pytest
import rclpy
from conftest import REPO_ROOT, spin_until

INSTALL = REPO_ROOT / 'ros2_ws' / 'install'
RECORD_NODE = str(INSTALL / 'coop_sim' / 'lib' / 'coop_sim' / 'record_node')
REPLAY_NODE = str(INSTALL / 'coop_sim' / 'lib' / 'coop_sim' / 'replay_node')

TICK_S = 0.02  # sim time step of the synthetic run; it is also published at this wall period
TICKS = 100
# topic -> publish every N ticks
EVERY = {
    '/leader/joint_states': 1,
    '/leader/joint_command': 1,
    '/leader/wrench/left': 1,
    '/leader/odom': 2,
    '/leader/gait_state': 5,
    '/leader/footstep_plan': 10,
}
TOPICS = ['/clock', *EVERY]
ATTACHED = REPO_ROOT / 'ros2_ws' / 'src' / 'coop_sim' / 'coop_sim' / 'scenarios' / 's1.yaml'   # any file
EXPECTED_COUNTS = {'/clock': TICKS, **{t: len(range(0, TICKS, n)) for t, n in EVERY.items()}}


def _stamp(msg, t_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)


def _messages(k: int) -> dict[str, object]:
    """The synthetic sensor/controller messages of tick k, stamped with t_k (contents vary with k)."""
    from geometry_msgs.msg import WrenchStamped
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import JointState

    from coop_msgs.msg import Footstep, FootstepPlan, GaitState, JointCommand

    t_ns = k * int(TICK_S * 1e9)
    names = ['left_hip_pitch_joint', 'left_knee_joint', 'right_ankle_roll_joint']
    js = JointState(name=names, position=[0.01 * k, -0.02 * k, 0.5], velocity=[1.0, 2.0, 3.0 + k])
    jc = JointCommand(name=names, position=[0.1 * k] * 3, velocity=[0.0] * 3, effort=[float(k)] * 3,
                      kp=[100.0] * 3, kd=[2.0] * 3)
    ws = WrenchStamped()
    ws.wrench.force.x, ws.wrench.force.z, ws.wrench.torque.y = 0.5 * k, -24.5, 0.01 * k
    od = Odometry()
    od.child_frame_id = 'pelvis'
    od.pose.pose.position.x, od.twist.twist.linear.x = 0.001 * k, 0.05
    gs = GaitState(support_foot=GaitState.SUPPORT_LEFT, status=GaitState.STATUS_OK, tick_ms=0.1 * k)
    gs.com.z = 0.64
    fp = FootstepPlan(steps=[Footstep(x=0.1 * j + 0.001 * k, y=(-1) ** j * 0.1, foot=j % 2, t_start=0.6 * j,
                                      duration=0.6) for j in range(3)])
    out = {'/leader/joint_states': js, '/leader/joint_command': jc, '/leader/wrench/left': ws,
           '/leader/odom': od, '/leader/gait_state': gs, '/leader/footstep_plan': fp}
    for topic, msg in out.items():
        _stamp(msg, t_ns)
        msg.header.frame_id = 'world' if topic != '/leader/wrench/left' else 'left_wrist'
    return {t: m for t, m in out.items() if k % EVERY[t] == 0}


def _stop(proc: subprocess.Popen, timeout_s: float = 15.0) -> tuple[int, str]:
    """SIGINT a recorder and return (exit status, stderr)."""
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=timeout_s)
    return proc.returncode, err


def _wait_for_subscribers(executor, node, topics, timeout_s=20.0) -> None:
    spin_until(executor, lambda: all(node.count_subscribers(t) > 0 for t in topics), timeout_s,
               f'a recorder subscribed to {topics}')


@pytest.fixture(scope='module')
def recording(tmp_path_factory, ros_domain_id) -> pathlib.Path:
    """Record the synthetic run through record_node (sim clock, small chunks); return the file."""
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rosgraph_msgs.msg import Clock

    out = tmp_path_factory.mktemp('mcap') / 'run.mcap'
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    executor = SingleThreadedExecutor(context=context)
    node = rclpy.create_node('synthetic_sim', context=context)
    executor.add_node(node)
    try:
        first = _messages(0)
        pubs = {t: node.create_publisher(type(first[t]), t, 100) for t in EVERY}
        clock_pub = node.create_publisher(Clock, '/clock', 100)
        proc = subprocess.Popen([RECORD_NODE, str(out), '--chunk-size', '4096', '--discovery-period', '0.1',
                                 '--attach', f'scenario.yaml={ATTACHED}'],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            _wait_for_subscribers(executor, node, TOPICS)
            t_start = time.monotonic()
            for k in range(TICKS):
                clock = Clock()
                clock.clock.sec, clock.clock.nanosec = divmod(k * int(TICK_S * 1e9), 1_000_000_000)
                clock_pub.publish(clock)
                time.sleep(0.002)  # lockstep: the clock tick, then the sensors stamped with it
                for topic, msg in _messages(k).items():
                    pubs[topic].publish(msg)
                executor.spin_once(timeout_sec=0.0)
                time.sleep(max(0.0, t_start + (k + 1) * TICK_S - time.monotonic()))
            time.sleep(0.5)
        finally:
            rc, err = _stop(proc)
        assert rc == 0, err
    finally:
        executor.remove_node(node)
        node.destroy_node()
        executor.shutdown()
        rclpy.shutdown(context=context)
    return out


def _by_topic(path, salvage=False) -> dict[str, list[tuple[int, object]]]:
    from coop_ros import mcap_io

    out: dict[str, list[tuple[int, object]]] = {}
    for topic, log_time_ns, msg in mcap_io.read_messages(path, salvage=salvage):
        out.setdefault(topic, []).append((log_time_ns, msg))
    return out


@pytest.mark.filterwarnings('ignore::DeprecationWarning')  # mcap_ros2.reader warns on import
def test_recording_is_a_valid_ros2_mcap_with_sim_log_times(recording):
    """Summary, zstd chunks, ros2msg schemas that mcap_ros2 decodes, log times from /clock."""
    from mcap.reader import make_reader
    from mcap_ros2.reader import read_ros2_messages

    with open(recording, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.statistics.message_count == sum(EXPECTED_COUNTS.values())
        assert len(summary.chunk_indexes) > 3
        assert {c.compression for c in summary.chunk_indexes} == {'zstd'}
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.topic for c in summary.channels.values()} == set(TOPICS)
        schema_names = {s.name for s in summary.schemas.values()}
        assert {'coop_msgs/msg/FootstepPlan', 'nav_msgs/msg/Odometry', 'rosgraph_msgs/msg/Clock'} <= schema_names
        assert sum(1 for _ in reader.iter_messages()) == summary.statistics.message_count
    plan_schema = next(s for s in summary.schemas.values() if s.name == 'coop_msgs/msg/FootstepPlan')
    assert 'MSG: coop_msgs/Footstep' in plan_schema.data.decode()
    assert 'MSG: builtin_interfaces/Time' in plan_schema.data.decode()

    # mcap_ros2's own CDR decoder (independent of rclpy) reads every message from the schemas
    decoded = list(read_ros2_messages(str(recording), log_time_order=False))
    counts: dict[str, int] = {}
    for m in decoded:
        counts[m.channel.topic] = counts.get(m.channel.topic, 0) + 1
    assert counts == EXPECTED_COUNTS
    plans = [m.ros_msg for m in decoded if m.channel.topic == '/leader/footstep_plan']
    assert [round(s.x, 6) for s in plans[3].steps] == [0.03, 0.13, 0.23]
    commands = [m.ros_msg for m in decoded if m.channel.topic == '/leader/joint_command']
    assert list(commands[7].effort) == [7.0, 7.0, 7.0]

    # log times are sim times: the latest /clock, i.e. each message's own stamp (lockstep)
    by_topic = _by_topic(recording)
    assert [t for t, _ in by_topic['/clock']] == [k * int(TICK_S * 1e9) for k in range(TICKS)]
    stamped = [(t, m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
               for topic, items in by_topic.items() if topic != '/clock' for t, m in items]
    assert all(abs(t - s) <= int(TICK_S * 1e9) for t, s in stamped)
    assert sum(t == s for t, s in stamped) >= 0.9 * len(stamped)


def test_replay_at_rate_5_reproduces_topics_counts_contents_and_scaled_timing(recording, tmp_path):
    """Replay at rate 5 while recording the replay (wall clock): same messages, 5x faster."""
    replayed = tmp_path / 'replayed.mcap'
    recorder = subprocess.Popen(
        [RECORD_NODE, str(replayed), '--clock', 'wall', '--discovery-period', '0.1', '--topics', *TOPICS],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(0.5)
        replay = subprocess.run([REPLAY_NODE, str(recording), '--rate', '5', '--wait-for-subscribers', '20'],
                                capture_output=True, text=True, timeout=60)
        assert replay.returncode == 0, replay.stderr
        time.sleep(0.3)
    finally:
        rc, err = _stop(recorder)
    assert rc == 0, err
    assert 'clock: recorded' in replay.stderr  # the recorded /clock is republished, not generated

    original, copy = _by_topic(recording), _by_topic(replayed)
    assert sorted(copy) == sorted(original) == sorted(TOPICS)
    for topic in TOPICS:
        assert len(copy[topic]) == EXPECTED_COUNTS[topic], topic
        assert [m for _, m in copy[topic]] == [m for _, m in original[topic]], topic

    # wall-clock log times of the replay: the original sim-time spacing divided by 5
    sim_span = (original['/clock'][-1][0] - original['/clock'][0][0]) * 1e-9
    wall = [t for t, _ in copy['/clock']]
    wall_span = (wall[-1] - wall[0]) * 1e-9
    assert sim_span / 5 * 0.75 < wall_span < sim_span / 5 * 1.5, (sim_span, wall_span)
    median_gap = statistics.median(b - a for a, b in zip(wall, wall[1:], strict=False)) * 1e-9
    assert TICK_S / 5 * 0.5 < median_gap < TICK_S / 5 * 1.5, median_gap


def _count_replayed(executor, node, topics, cmd, min_expected) -> tuple[subprocess.CompletedProcess, dict]:
    """Run a replay with subscribers in this process; return its result and the messages received."""
    from geometry_msgs.msg import Twist
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    types = {'/clock': Clock, '/leader/joint_states': JointState, '/leader/cmd_vel': Twist}
    got: dict[str, list] = {t: [] for t in topics}
    for t in topics:
        node.create_subscription(types[t], t, got[t].append, 1000)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        spin_until(executor, lambda: proc.poll() is not None, 60.0, 'the replay to finish')
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline and sum(map(len, got.values())) < min_expected:
            executor.spin_once(timeout_sec=0.05)
        out, err = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err), got


def test_truncated_recording_names_file_and_offset_and_salvage_replays_prefix(recording, tmp_path, executor):
    from coop_ros import mcap_io

    data = recording.read_bytes()
    truncated = tmp_path / 'truncated.mcap'
    truncated.write_bytes(data[: int(len(data) * 0.6)])

    result = subprocess.run([REPLAY_NODE, str(truncated)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, result.stderr
    assert str(truncated) in result.stderr and 'byte offset' in result.stderr
    assert 'Traceback' not in result.stderr
    scan = mcap_io.scan(truncated)
    assert scan.error is not None and f'byte offset {scan.error.offset} ' in result.stderr
    expected = scan.message_counts['/leader/joint_states']
    assert 0 < expected < EXPECTED_COUNTS['/leader/joint_states']

    node = rclpy.create_node('salvage_listener', context=executor.context)
    executor.add_node(node)
    cmd = [REPLAY_NODE, str(truncated), '--salvage', '--rate', '20', '--topics', '/leader/joint_states',
           '--wait-for-subscribers', '20']
    result, got = _count_replayed(executor, node, ['/leader/joint_states', '/clock'], cmd, expected)
    assert result.returncode == 0, result.stderr
    assert 'byte offset' in result.stderr
    assert len(got['/leader/joint_states']) == expected
    assert got['/clock'], 'a /clock is generated when /clock is not replayed'
    assert [m.position[0] for m in got['/leader/joint_states']] == pytest.approx([0.01 * k for k in range(expected)])


def test_attached_file_is_read_back_also_from_a_truncated_recording(recording, tmp_path):
    from coop_ros import mcap_io

    assert mcap_io.read_attachments(recording) == {'scenario.yaml': ATTACHED.read_bytes()}
    truncated = tmp_path / 'truncated.mcap'
    truncated.write_bytes(recording.read_bytes()[: int(recording.stat().st_size * 0.6)])
    with pytest.raises(mcap_io.McapReadError, match='byte offset'):
        mcap_io.read_attachments(truncated)
    assert mcap_io.read_attachments(truncated, salvage=True) == {'scenario.yaml': ATTACHED.read_bytes()}


def test_corrupted_chunk_is_reported_with_its_offset(recording, tmp_path):
    from mcap.reader import make_reader

    from coop_ros import mcap_io

    with open(recording, 'rb') as f:
        chunk = make_reader(f).get_summary().chunk_indexes[2]
    data = bytearray(recording.read_bytes())
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data[middle:middle + 32] = bytes(32)  # damage the compressed payload of the third chunk
    corrupted = tmp_path / 'corrupted.mcap'
    corrupted.write_bytes(bytes(data))
    result = subprocess.run([REPLAY_NODE, str(corrupted)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert f'{corrupted}: MCAP read failed at byte offset {chunk.chunk_start_offset} ' in result.stderr
    assert 'Traceback' not in result.stderr
    error = mcap_io.scan(corrupted).error
    assert error is not None and error.offset == chunk.chunk_start_offset


@pytest.mark.parametrize(
    'cmd',
    [
        [REPLAY_NODE, '/nonexistent/run.mcap'],
        [str(REPO_ROOT / 'scripts' / 'replay.sh'), '/nonexistent/run.mcap'],
    ],
    ids=['replay_node', 'replay.sh'],
)
def test_nonexistent_file_exits_2_with_one_line(cmd):
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == ['replay_node: error: no such file: /nonexistent/run.mcap']


@pytest.mark.parametrize(
    'args',
    [
        ['record.sh'],
        ['record.sh', 'out.txt'],
        ['record.sh', '/nonexistent_dir/run.mcap'],
        ['record.sh', '/tmp/x.mcap', '--duration', '-1'],
        ['record.sh', '/tmp/x.mcap', '--attach', 'scenario.yaml=/nonexistent/s1.yaml'],
        ['replay.sh'],
        ['replay.sh', '/tmp/x.mcap', '--rate', '0'],
        ['teleop.sh', '--speed', '-0.1'],
        ['teleop.sh', '--topic'],
    ],
)
def test_scripts_reject_bad_arguments_with_exit_2(args):
    result = subprocess.run([str(REPO_ROOT / 'scripts' / args[0]), *args[1:]], capture_output=True, text=True,
                            timeout=60, stdin=subprocess.DEVNULL)
    assert result.returncode == 2, (result.stdout, result.stderr)
    assert 'error' in result.stderr and 'Traceback' not in result.stderr


def test_unknown_type_is_skipped_with_one_warning_per_topic(tmp_path, executor):
    from geometry_msgs.msg import Twist
    from rclpy.serialization import serialize_message

    from coop_ros import mcap_io

    path = tmp_path / 'mystery.mcap'
    with mcap_io.RecordingWriter(path) as writer:
        a = writer.add_topic('/mystery/a', 'not_a_pkg/msg/Thing', definition='int32 a\n')
        b = writer.add_topic('/mystery/b', 'not_a_pkg/msg/Other', definition='float64 b\n')
        cmd = writer.add_topic('/leader/cmd_vel', 'geometry_msgs/msg/Twist')
        for k in range(10):
            t = k * 10_000_000
            writer.write(a, b'\x00\x01\x00\x00' + k.to_bytes(4, 'little'), t)
            writer.write(b, b'\x00\x01\x00\x00' + bytes(8), t + 1)
            twist = Twist()
            twist.linear.x = 0.01 * k
            writer.write(cmd, serialize_message(twist), t + 2)
    node = rclpy.create_node('mystery_listener', context=executor.context)
    executor.add_node(node)
    cmdline = [REPLAY_NODE, str(path), '--rate', '10', '--wait-for-subscribers', '20', '--no-clock']
    result, got = _count_replayed(executor, node, ['/leader/cmd_vel'], cmdline, 10)
    assert result.returncode == 0, result.stderr
    assert [m.linear.x for m in got['/leader/cmd_vel']] == pytest.approx([0.01 * k for k in range(10)])
    lines = result.stderr.splitlines()
    assert sum('/mystery/a' in line for line in lines) == 1, result.stderr
    assert sum('/mystery/b' in line for line in lines) == 1, result.stderr
    assert 'Traceback' not in result.stderr
