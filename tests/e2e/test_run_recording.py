"""run_scenario records every topic from t = 0 with sim-clock log times; plot_run draws the run from the file alone."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
from conftest import REPO_ROOT

DURATION_S = 2.0
TICKS = 200


def test_scenario_recording_is_complete_from_the_first_tick_and_plots_from_the_file_alone(tmp_path):
    from coop_ros import mcap_io
    from coop_sim.scene import SCENE_TOPIC

    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    run = tmp_path / 'run'
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out', str(run),
         '--duration', str(DURATION_S)], env=env, capture_output=True, text=True, timeout=300)
    assert (run / 'run.mcap').exists(), result.stderr[-3000:]
    stamps: dict[str, list[tuple[int, int]]] = {}
    for topic, log_ns, msg in mcap_io.read_messages(run / 'run.mcap'):
        if topic == SCENE_TOPIC:        # markers, stamped per marker (tests/e2e/test_scene_live.py)
            continue
        stamp = msg.clock if topic == '/clock' else msg.header.stamp
        stamps.setdefault(topic, []).append((log_ns, stamp.sec * 1_000_000_000 + stamp.nanosec))
    per_tick = ['/clock', '/object/pose'] + [f'/{a}/{n}' for a in ('leader', 'follower')
                                             for n in ('joint_states', 'odom', 'wrench/left', 'wrench/right',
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
    # mostly its own tick; a busy recorder may take a message a few ticks late (processes race)
    for topic, rows in stamps.items():
        lags = np.array([log - s for log, s in rows])
        assert np.all(np.abs(lags) <= 10 * tick_ns), (topic, lags.min(), lags.max())
        if topic in per_tick:      # a sparse topic (footstep plans: a few messages) has no meaningful fraction
            assert np.mean(np.abs(lags) <= tick_ns) >= 0.9, topic

    plots = tmp_path / 'plots'
    result = subprocess.run([str(REPO_ROOT / 'scripts' / 'plot_run.sh'), str(run / 'run.mcap'), '--out', str(plots)],
                            env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    for name in ('velocity.png', 'footsteps.png'):
        assert (plots / name).stat().st_size > 10_000, name


def test_plot_run_rejects_a_missing_file_with_exit_2(tmp_path):
    result = subprocess.run([str(REPO_ROOT / 'scripts' / 'plot_run.sh'), str(tmp_path / 'nope.mcap'), '--out',
                             str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 2
    assert 'nope.mcap' in result.stderr and 'Traceback' not in result.stderr
