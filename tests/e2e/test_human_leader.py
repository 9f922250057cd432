"""A human in place of the leader: compliant hands on the table, the unchanged follower node walks with them."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import REPO_ROOT

HANDS_SPEED_MPS, HANDS_START_S = 0.05, 1.0      # h1: the human's hands walk along +x from t = 1 s


@pytest.mark.parametrize('duration_s', [8.0, pytest.param(15.0, marks=pytest.mark.slow)])
def test_human_leader_table_follower_walks_with_the_hands(tmp_path, duration_s):
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 'h1', '--out', str(tmp_path), '--no-record',
         '--duration', str(duration_s)],
        env=env, capture_output=True, text=True, timeout=600,
    )
    assert (tmp_path / 'metrics.json').exists(), result.stderr[-3000:]
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert m['completed'], m['end_reason']
    assert m['sim_time_s'] >= duration_s - 0.01
    assert m['fallen'] == {'follower': False}
    assert m['grasp_kept']
    # the follower's base comes along with the hands (0.35 m in 8 s, 0.70 m in 15 s)
    hands_m = HANDS_SPEED_MPS * (duration_s - HANDS_START_S)
    assert m['follower_base_displacement_m'][0] > 0.7 * hands_m, m['follower_base_displacement_m']
    assert abs(m['follower_base_displacement_m'][1]) < 0.15
    assert m['object_path_rmse_m'] < 0.05
    assert m['follower_velocity_rmse_mps'] < 0.06

    # the follower's code path is the robot-leader one: same executable, same arguments, same parameter file
    procs = json.loads((tmp_path / 'processes.json').read_text())
    assert set(procs) == {'sim', 'follower'}          # no leader process: the sim holds the human's hands
    follower = procs['follower']
    assert follower[0].endswith('/coop_follower/lib/coop_follower/follower_node')
    assert follower[1:] == ['--params', str(tmp_path / 'follower_params.yaml')]
    from coop_sim.agent_files import write_follower_params
    from coop_sim.scenario import load_scenario

    write_follower_params(load_scenario('s1'), tmp_path / 'robot_leader_params.yaml')
    assert (tmp_path / 'follower_params.yaml').read_text() == (tmp_path / 'robot_leader_params.yaml').read_text()
