"""Each fault kind through the real three-process run (sim_node injects, the agent nodes cope). Slow."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import REPO_ROOT

from coop_sim.metrics import landing_steps_m

T = 2.0
FOLLOWER_FAULTS = {
    'push': {'kind': 'push', 'agent': 'follower', 'force': [0.0, 40.0, 0.0], 'duration': 0.2},
    'wrench_nan': {'kind': 'wrench_nan', 'agent': 'follower', 'duration': 0.2},
    'sensor_dropout': {'kind': 'sensor_dropout', 'agent': 'follower', 'duration': 0.2},
    'object_mass': {'kind': 'object_mass', 'mass': 15.0},      # unweighed: it was weighed at 10 kg
}


def _run(tmp_path, fault: dict, leader: str, duration: float) -> tuple[dict, str]:
    scenario = {'name': f'fault_{fault["kind"]}', 'duration': duration, 'object': {'kind': 'table', 'mass': 10.0},
                'leader': {'kind': leader, 'velocity_profile': [[0.0, 0.0, 0.0, 0.0], [1.0, 0.05, 0.0, 0.0]]},
                'faults': [dict(fault, t=T)]}
    path = tmp_path / 'scenario.yaml'
    path.write_text(yaml.safe_dump(scenario))
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), str(path), '--out',
                             str(tmp_path / 'out'), '--no-record'], env=env, capture_output=True, text=True,
                            timeout=600)
    assert (tmp_path / 'out' / 'metrics.json').exists(), result.stderr[-3000:]
    return json.loads((tmp_path / 'out' / 'metrics.json').read_text()), result.stderr


@pytest.mark.slow
@pytest.mark.parametrize('name', sorted(FOLLOWER_FAULTS))
def test_follower_fault_over_ros(tmp_path, name):
    m, _ = _run(tmp_path, FOLLOWER_FAULTS[name], 'human', 5.0)
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'follower': False} and m['grasp_kept']
    assert m['unresponsive_agents'] == []
    if name == 'wrench_nan':          # 20 ticks x 2 wrists rejected and counted, then held
        assert m['rejected_inputs']['follower'] >= 40
        assert m['hold_s']['follower'] >= 0.09
    if name == 'sensor_dropout':      # held ticks on /clock once the input is 100 ms old (about 9 of them)
        assert m['hold_s']['follower'] >= 0.06
        assert m['solver_failures']['follower'] == 0


@pytest.mark.slow
def test_leader_crash_kills_the_leader_process_and_the_run_goes_on(tmp_path):
    m, log = _run(tmp_path, {'kind': 'leader_crash'}, 'robot', 4.0)
    assert 'leader process killed (leader_crash fault)' in log
    assert m['sim_time_s'] > T + 0.3           # the sim did not stop with the leader
    assert m['unresponsive_agents'] == []       # a crashed leader is not waited for


@pytest.mark.slow
def test_after_a_leader_crash_the_follower_lets_go_stops_within_2_s_and_stays_up(tmp_path):
    m, _ = _run(tmp_path, {'kind': 'leader_crash'}, 'robot', 6.0)
    assert m['completed'], m['end_reason']
    assert not m['fallen']['follower']
    assert T < m['hands_opened_s']['follower'] < T + 2.0     # the follower's own decision, from its wrists
    assert m['hold_s']['follower'] >= 6.0 - (T + 2.0)        # standing from then on


@pytest.mark.slow
def test_follower_crash_kills_the_follower_process_and_the_run_goes_on(tmp_path):
    m, log = _run(tmp_path, {'kind': 'follower_crash', 'agent': 'follower'}, 'robot', 4.0)
    assert 'follower process killed (follower_crash fault)' in log
    assert m['sim_time_s'] > T + 0.3            # the sim did not stop with the follower
    assert m['unresponsive_agents'] == []       # a crashed follower is not waited for
    assert not m['fallen']['leader']


@pytest.mark.slow
def test_a_blocked_follower_told_on_its_fault_topic_steps_in_place_then_walks_on(tmp_path):
    m, _ = _run(tmp_path, {'kind': 'follower_blocked', 'agent': 'follower', 'duration': 1.0}, 'human', T + 1.7)
    assert m['completed'], m['end_reason']
    assert not m['fallen']['follower'] and m['grasp_kept']
    with np.load(tmp_path / 'out' / 'timeseries.npz') as ts:
        landed = ts['landed_follower']
    during = landing_steps_m(landed, T + 0.5, T + 1.0)
    assert during.size >= 1 and (during < 0.01).all(), during            # stepping in place
    after = landing_steps_m(landed, T + 1.0, T + 1.7)
    assert after.size >= 1 and (after > 0.02).any(), after               # then following again
