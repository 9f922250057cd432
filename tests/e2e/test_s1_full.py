"""Paper Simulation 1 in full (30 s, three processes, lockstep): the paper's tracking figures."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import REPO_ROOT


@pytest.mark.slow
def test_s1_full_completes_and_meets_the_tracking_targets(tmp_path):
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out',
                             str(tmp_path)], env=env, capture_output=True, text=True, timeout=1200)
    assert (tmp_path / 'metrics.json').exists(), result.stderr[-3000:]
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'leader': False, 'follower': False}
    assert m['grasp_kept']
    assert m['follower_velocity_rmse_mps'] <= 0.03
    assert m['object_path_rmse_m'] <= 0.10
    assert (tmp_path / 'run.mcap').stat().st_size > 1_000_000
    assert (tmp_path / 'velocity.png').stat().st_size > 10_000
