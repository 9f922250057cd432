"""scripts/teleop.sh {human|leader}: a real-time run driven from the keyboard (through a pseudo-terminal)."""

from __future__ import annotations

import json
import os
import pty
import select
import signal
import subprocess
import time

import numpy as np
import pytest
from conftest import REPO_ROOT


def _read_available(fd: int, seconds: float) -> bytes:
    out, end = b'', time.monotonic() + seconds
    while time.monotonic() < end:
        ready, _, _ = select.select([fd], [], [], 0.05)
        if ready:
            try:
                out += os.read(fd, 4096)
            except OSError:
                break
    return out


@pytest.mark.slow     # real time: about 20 s of wall clock each
@pytest.mark.parametrize('mode', ['human', 'leader'])
def test_keyboard_drives_the_leader_side_and_the_follower_comes_along(tmp_path, mode):
    out = tmp_path / 'run'
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    primary, secondary = pty.openpty()
    proc = subprocess.Popen([str(REPO_ROOT / 'scripts' / 'teleop.sh'), mode, '--out', str(out), '--speed', '0.05',
                             '--key-timeout', '0.6'], stdin=secondary, stdout=secondary, stderr=secondary, env=env,
                            start_new_session=True)
    os.close(secondary)
    try:
        screen = _read_available(primary, 12.0)        # the run starts; the human stands (zero twist)
        assert b'Moving around' in screen or b'i' in screen, screen[-500:]
        end = time.monotonic() + 4.0
        while time.monotonic() < end:                  # hold 'i' (forward): key repeat every 0.1 s
            os.write(primary, b'i')
            screen += _read_available(primary, 0.1)
        screen += _read_available(primary, 1.0)
        os.write(primary, b'\x03')                    # Ctrl-C: teleop exits, the run is stopped
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:     # SIGTERM first: run_scenario stops the nodes it started in sessions of their own
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
        os.close(primary)
    deadline = time.monotonic() + 30
    while not (out / 'metrics.json').exists() and time.monotonic() < deadline:
        time.sleep(0.2)
    m = json.loads((out / 'metrics.json').read_text())
    assert not any(m['fallen'].values()) and m['grasp_kept'], m['end_reason']
    series = np.load(out / 'timeseries.npz')
    moved = series['object'][-1, 0] - series['object'][0, 0]
    assert 0.05 < moved < 0.4, moved                  # about 0.05 m/s for 4 s of keys, nothing before
    assert series['base_follower'][-1, 0] - series['base_follower'][0, 0] > 0.03
    procs = json.loads((out / 'processes.json').read_text())
    leader_side = set() if mode == 'human' else {'leader'}
    assert '--realtime' in procs['sim'] and set(procs) == {'sim', 'follower', 'record'} | leader_side
    assert m['realtime_factor'] <= 1.05, m['realtime_factor']     # paced: never ahead of the wall clock
    # judged by what the keyboard sent (0.05 m/s for about 4 s, integrated), not by the scenario's profile
    assert m['reference_source'] == ('/human/cmd_vel' if mode == 'human' else '/leader/cmd_vel')
    assert 0.1 < series['reference'][-1, 0] < 0.3, series['reference'][-1]
    assert m['object_path_rmse_m'] < 0.1
    # the live status line: sim time, real-time factor, the follower walking, the object moving
    status = screen.decode('utf-8', 'replace').split('\x1b[K')
    assert any(line.startswith('sim ') and 'RTF 0.' in line and 'follower walking' in line for line in status), \
        status[-3:]
