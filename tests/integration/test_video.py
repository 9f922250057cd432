"""The run's video (coop_sim.video): saved frames of a short real in-process run, rendered, encoded as H.264 and
decoded back with the same package (imageio-ffmpeg); the camera that follows the object."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import short_inprocess_run

DURATION_S = 2.0
SIZE = (160, 96)


@pytest.fixture(scope='module')
def short_run(tmp_path_factory):
    """2 s of s1 in one process; its timeseries.npz holds the frames."""
    out = tmp_path_factory.mktemp('video_s1')
    scenario, metrics = short_inprocess_run(out, 's1', DURATION_S)
    return scenario, out, metrics


def test_the_run_saves_its_whole_state_at_the_video_frame_rate(short_run):
    from coop_sim.coop_world import CoopWorld
    from coop_sim.video import VIDEO_FRAME_RATE_HZ

    scenario, out, metrics = short_run
    d = np.load(out / 'timeseries.npz')
    n = math.floor(metrics['sim_time_s'] * VIDEO_FRAME_RATE_HZ + 1e-6) + 1      # t = 0, 1/25, ..., the end
    assert d['frame_t'] == pytest.approx(np.arange(n) / VIDEO_FRAME_RATE_HZ, abs=1e-6)
    assert d['frame_qpos'].shape == (n, CoopWorld(scenario).model.nq)
    # the ticks' states, as the snapshots (every 0.5 s) saw them where both were saved (t = 0, 1, 2 s)
    common = [(t, q) for t, q in zip(d['snapshot_t'], d['snapshot_qpos'], strict=True)
              if abs(t * VIDEO_FRAME_RATE_HZ - round(t * VIDEO_FRAME_RATE_HZ)) < 1e-6]
    assert len(common) == 3
    for t, q in common:
        assert d['frame_qpos'][int(round(t * VIDEO_FRAME_RATE_HZ))] == pytest.approx(q)


def test_video_decodes_with_the_frames_size_and_duration_of_the_run(short_run):
    import imageio_ffmpeg

    from coop_sim.video import render_run_video, video_info

    scenario, out, metrics = short_run
    path = out / 'run.mp4'
    stats = render_run_video(out / 'timeseries.npz', scenario, path, SIZE)
    n = len(np.load(out / 'timeseries.npz')['frame_t'])
    assert stats.frames == n
    info = video_info(path)
    assert info.codec == 'h264'
    assert info.frames == n and info.size == SIZE and info.frame_rate_hz == 25.0
    assert info.duration_s == pytest.approx(n / 25.0, abs=0.02)
    assert info.duration_s == pytest.approx(metrics['sim_time_s'] + 1 / 25.0, abs=0.02)
    reader = imageio_ffmpeg.read_frames(str(path))
    next(reader)
    frames = [np.frombuffer(f, np.uint8).reshape(SIZE[1], SIZE[0], 3) for f in reader]
    first, last = frames[0].astype(float), frames[-1].astype(float)
    assert float(np.std(first)) > 10.0, 'a blank frame'
    # the overlay band (time, command) at the top left: white text on a dark band
    band = first[:SIZE[1] // 5, :SIZE[0] // 2]
    assert band.max() > 200 and np.median(band) < 90
    # the robots move while the camera follows: the pictures change
    assert float(np.abs(last - first).mean()) > 1.0
    # run_all_scenarios' report links the video
    from coop_sim.scenario_report import report_md, row_of

    text = report_md([row_of(out.name, metrics, 1.0, out.parent)], 'in process')
    row = next(line for line in text.splitlines() if line.startswith(f'| {out.name} |'))
    assert f'[video]({out.name}/run.mp4)' in row


def test_follow_camera_looks_at_the_object_and_turns_with_its_yaw():
    from coop_sim.video import CAMERA_AZIMUTH_FROM_OBJECT_DEG, CAMERA_HEIGHT_BELOW_OBJECT_M, follow_camera_track

    t = np.arange(0, 20.0, 0.04)
    yaw = 0.2 * t + 0.03 * np.sin(2 * np.pi * t / 1.2)             # a turn (past +-pi) with the gait's sway on it
    poses = np.column_stack([np.cos(yaw) * 2.0, np.sin(yaw) * 2.0, np.full_like(t, 0.8), np.angle(np.exp(1j * yaw))])
    lookat, azimuth = follow_camera_track(t, poses, window_s=1.2)
    inner = slice(50, -50)
    circle = np.column_stack([np.cos(0.2 * t), np.sin(0.2 * t)]) * 2.0       # the path without the sway
    assert lookat[inner, :2] == pytest.approx(circle[inner], abs=0.02)
    assert lookat[:, 2] == pytest.approx(0.8 - CAMERA_HEIGHT_BELOW_OBJECT_M)
    # across the wrap at +-pi the azimuth goes on smoothly; the sway (one cycle in the window) is averaged out
    assert np.all(np.abs(np.diff(azimuth)) < 1.0)
    assert azimuth[inner] == pytest.approx(np.degrees(0.2 * t[inner]) + CAMERA_AZIMUTH_FROM_OBJECT_DEG, abs=0.5)


def test_parse_size_rejects_odd_or_malformed_sizes():
    from coop_sim.video import parse_size

    assert parse_size('640x360') == (640, 360)
    for bad in ('640', '641x360', 'axb', '8x8', '640x360x2'):
        with pytest.raises(ValueError):
            parse_size(bad)
