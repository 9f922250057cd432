"""run_scenario records every topic from t = 0 with sim-clock log times; plot_run draws the run from the file alone
and render.sh makes its video from the file alone (as run_scenario --video does from the sim's output)."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT

DURATION_S = 2.0
TICKS = 200
VIDEO_SIZE = '160x96'
ENV = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')


@pytest.fixture(scope='module')
def run(tmp_path_factory):
    """2 s of s1 as three processes, recorded, with its video."""
    run = tmp_path_factory.mktemp('recorded') / 'run'
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out', str(run),
         '--duration', str(DURATION_S), '--no-snapshots', '--video', '--video-size', VIDEO_SIZE], env=ENV,
        capture_output=True, text=True, timeout=400)
    assert (run / 'run.mcap').exists(), result.stderr[-3000:]
    return run, result


def test_scenario_recording_is_complete_from_the_first_tick_and_plots_from_the_file_alone(run, tmp_path):
    from coop_ros import mcap_io
    from coop_sim.scene import SCENE_TOPIC

    run, _ = run
    stamps: dict[str, list[tuple[int, int]]] = {}
    for topic, log_ns, msg in mcap_io.read_messages(run / 'run.mcap'):
        if topic == SCENE_TOPIC:        # markers, stamped per marker (tests/e2e/test_scene_live.py)
            continue
        stamp = msg.clock if topic == '/clock' else msg.header.stamp
        stamps.setdefault(topic, []).append((log_ns, stamp.sec * 1_000_000_000 + stamp.nanosec))
    per_tick = ['/clock', '/object/pose'] + [f'/{a}/{n}' for a in ('leader', 'follower')
                                             for n in ('sensors', 'joint_states', 'odom', 'wrench/left',
                                                       'wrench/right', 'sole_wrench/left', 'sole_wrench/right',
                                                       'joint_command', 'gait_state')]
    tick_ns = 10_000_000
    for topic in per_tick:
        got = sorted(s for _, s in stamps.get(topic, []))
        # every tick is there; a stamp may appear again where the sim resent its sensors while an agent was
        # still discovering it (startup on a loaded machine), and then the agent repeated its answer
        assert sorted(set(got)) == [k * tick_ns for k in range(TICKS)], (topic, len(got), got[:3])
        assert len(got) - len(set(got)) <= 10, (topic, len(got))
    assert stamps['/follower/footstep_plan'] and stamps['/leader/footstep_plan']
    # log times from the sim clock (not the wall clock): the latest /clock when the recorder took the message,
    # mostly its own tick; a busy recorder may take a message some ticks late (processes race: 13 ticks seen on a
    # loaded machine), and a wall-clock log time would be decades off
    for topic, rows in stamps.items():
        lags = np.array([log - s for log, s in rows])
        assert np.all(np.abs(lags) <= 50 * tick_ns), (topic, lags.min(), lags.max())
        if topic in per_tick:      # a sparse topic (footstep plans: a few messages) has no meaningful fraction
            assert np.mean(np.abs(lags) <= tick_ns) >= 0.9, topic

    plots = tmp_path / 'plots'
    result = subprocess.run([str(REPO_ROOT / 'scripts' / 'plot_run.sh'), str(run / 'run.mcap'), '--out', str(plots)],
                            env=ENV, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    for name in ('velocity.png', 'footsteps.png'):
        assert (plots / name).stat().st_size > 10_000, name


@pytest.mark.filterwarnings('ignore::DeprecationWarning')  # mcap_ros2.reader warns on import
def test_standard_sensor_topics_decode_with_a_third_party_reader_and_match_the_bundles(run):
    """mcap_ros2's own CDR decoder (not rclpy) reads the standard topics the recorder rebuilt from the sensor
    bundles: standard schemas, the robot's joint names, every bundle's readings at the same stamp."""
    from mcap.reader import make_reader
    from mcap_ros2.reader import read_ros2_messages

    from coop_control.robot_model import load_robot

    run, _ = run
    with open(run / 'run.mcap', 'rb') as f:
        summary = make_reader(f).get_summary()
    types = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert types['/follower/joint_states'] == 'sensor_msgs/msg/JointState'
    assert types['/follower/odom'] == 'nav_msgs/msg/Odometry'
    assert types['/follower/wrench/left'] == types['/follower/wrench/right'] == 'geometry_msgs/msg/WrenchStamped'
    assert types['/follower/sensors'] == 'coop_msgs/msg/SensorBundle'
    by_stamp: dict[str, dict[int, object]] = {}
    topics = ['/follower/sensors', '/follower/joint_states', '/follower/odom', '/follower/wrench/right']
    for m in read_ros2_messages(str(run / 'run.mcap'), topics=topics):
        stamp = m.ros_msg.header.stamp
        by_stamp.setdefault(m.channel.topic, {})[stamp.sec * 1_000_000_000 + stamp.nanosec] = m.ros_msg
    bundles = by_stamp['/follower/sensors']
    assert len(bundles) == TICKS
    names = list(load_robot('g1').joint_names)
    for stamp, bundle in bundles.items():
        joints = by_stamp['/follower/joint_states'][stamp]
        assert list(joints.name) == names
        assert list(joints.position) == list(bundle.joint_positions)
        p = by_stamp['/follower/odom'][stamp].pose.pose.position
        assert [p.x, p.y, p.z] == list(bundle.base_position)
        f = by_stamp['/follower/wrench/right'][stamp].wrench.force
        assert [f.x, f.y, f.z] == list(bundle.wrench_right[:3])


def test_plot_run_rejects_a_missing_file_with_exit_2(tmp_path):
    result = subprocess.run([str(REPO_ROOT / 'scripts' / 'plot_run.sh'), str(tmp_path / 'nope.mcap'), '--out',
                             str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert 'nope.mcap' in result.stderr and 'Traceback' not in result.stderr


def test_video_of_the_run_and_from_the_recording_alone_show_the_same_states(run, tmp_path):
    from coop_sim.coop_world import CoopWorld
    from coop_sim.scenario import load_scenario
    from coop_sim.video import frames_from_recording, frames_from_timeseries, scenario_of_recording, video_info

    run, result = run
    frames = len(np.load(run / 'timeseries.npz')['frame_t'])
    assert frames == 51                                          # t = 0, 0.04, ..., 2.0 s
    info = video_info(run / 'run.mp4')
    assert (info.frames, info.size, info.frame_rate_hz, info.codec) == (frames, (160, 96), 25.0, 'h264'), \
        result.stderr[-2000:]
    # the recording says which scenario it is
    scenario = scenario_of_recording(run / 'run.mcap')
    assert scenario.name == load_scenario('s1').name and scenario.leader == load_scenario('s1').leader

    out = tmp_path / 'from_recording.mp4'
    rendered = subprocess.run([str(REPO_ROOT / 'scripts' / 'render.sh'), str(run / 'run.mcap'), '--out', str(out),
                               '--size', VIDEO_SIZE], env=ENV, capture_output=True, text=True, timeout=300)
    assert rendered.returncode == 0, rendered.stderr[-2000:]
    info = video_info(out)
    # the sensors of the last tick are stamped 1.99 s: frames at 0, 0.04, ..., 1.96 s
    assert (info.frames, info.size, info.frame_rate_hz) == (50, (160, 96), 25.0)
    # the joint states, base poses and object pose put back into the model are the states the sim saved
    world = CoopWorld(scenario)
    from_recording = frames_from_recording(run / 'run.mcap', world)
    from_run = frames_from_timeseries(run / 'timeseries.npz', scenario)
    n = len(from_recording.t_s)
    assert from_recording.t_s == pytest.approx(from_run.t_s[:n], abs=1e-9)
    robots = np.concatenate([np.arange(r.root_qpos, r.root_qpos + 7) for r in world.robots.values()]
                            + [r.qpos_adr for r in world.robots.values()])
    assert from_recording.qpos[:, robots] == pytest.approx(from_run.qpos[:n, robots], abs=1e-9)
    # /object/pose is the body pose of the last physics substep (2 ms before the tick's state): within 1 mm
    assert np.abs(from_recording.qpos - from_run.qpos[:n]).max() < 1e-3
    assert from_recording.command == pytest.approx(from_run.command[:n])
