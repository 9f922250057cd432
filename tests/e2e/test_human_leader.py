"""A human in place of the leader: compliant hands on the table, the unchanged follower node walks with them."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import REPO_ROOT


def test_human_leader_table_15_s_follower_walks_with_the_hands(tmp_path):
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 'h1', '--out', str(tmp_path), '--no-record'],
        env=env, capture_output=True, text=True, timeout=600,
    )
    assert (tmp_path / 'metrics.json').exists(), result.stderr[-3000:]
    m = json.loads((tmp_path / 'metrics.json').read_text())
    assert m['completed'], m['end_reason']
    assert m['sim_time_s'] >= 14.99
    assert m['fallen'] == {'follower': False}
    assert m['grasp_kept']
    # the hands walk 0.70 m along +x (0.05 m/s from t = 1 s); the follower's base comes along
    assert m['follower_base_displacement_m'][0] > 0.5, m['follower_base_displacement_m']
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
