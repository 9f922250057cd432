"""Scenario 1, short: sim, leader and follower as three processes, coupled only through the table."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import REPO_ROOT


def test_short_carry_both_up_grasp_held_follower_walks_with_the_leader(tmp_path):
    # 4 s of sim time: standing 0.5 s, first step at 1.1 s, then about 5 steps each at 0.05 m/s.
    # (Known limit, see the issue note: with the current whole-body controller the leader falls near
    # t = 4.4 s, so the 6 s run is not in this suite yet.)
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out', str(tmp_path),
         '--duration', '4.0', '--no-record'],   # run_scenario picks a domain of its own (not the session's)
        env=env, capture_output=True, text=True, timeout=300,
    )
    assert (tmp_path / 'metrics.json').exists(), result.stderr[-3000:]
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'leader': False, 'follower': False}
    assert m['grasp_kept']
    # the object moves along +x; the follower's base has followed it by more than 5 cm
    assert m['follower_base_displacement_m'][0] > 0.05, m['follower_base_displacement_m']
    assert m['sim_time_s'] >= 3.99
    assert (tmp_path / 'velocity.png').stat().st_size > 10_000
