"""Scenario 1, short: sim, leader and follower as three processes, coupled only through the table.

Two lockstep runs with the same seed give the same follower footsteps (lockstep determinism), and
the one-process runner (no ROS) reproduces the three-process run: the ROS edge loses nothing.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT

# Standing 0.5 s, first step at 1.1 s, then about 8 steps each at 0.05 m/s (the short run).
DURATION_S = 6.0
ENV = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')


def _run_scenario(out) -> dict:
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out', str(out),
         '--duration', str(DURATION_S), '--no-record'],   # run_scenario picks a domain of its own
        env=ENV, capture_output=True, text=True, timeout=300,
    )
    assert (out / 'metrics.json').exists(), result.stderr[-3000:]
    return json.loads((out / 'metrics.json').read_text())


@pytest.fixture(scope='module')
def two_runs(tmp_path_factory):
    return [(_run_scenario(d), np.load(d / 'timeseries.npz'))
            for d in (tmp_path_factory.mktemp('run_a'), tmp_path_factory.mktemp('run_b'))]


def test_short_carry_both_up_grasp_held_follower_walks_with_the_leader(two_runs):
    m, series = two_runs[0]
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'leader': False, 'follower': False}
    assert m['grasp_kept']
    assert m['sim_time_s'] >= DURATION_S - 0.011
    # the object moves along +x; the follower's base has followed it by more than 5 cm
    assert m['follower_base_displacement_m'][0] > 0.05, m['follower_base_displacement_m']
    assert series['object'][-1, 0] > 0.05
    assert len(series['landed_follower']) >= 6
    for key in ('wall_time_s', 'realtime_factor', 'object_path_rmse_m', 'follower_velocity_rmse_mps',
                'max_follower_hand_force_n', 'timing_ms'):
        assert key in m, key
    assert set(m['timing_ms']) == {'leader', 'follower'}


def test_gait_states_carry_what_each_agent_commanded_into_its_metrics(two_runs):
    """Over ROS the sim learns each agent's commanded CoM acceleration, planned ZMP, w_hat and mpc_state from its
    gait state alone, and reports whole-body tracking per agent."""
    from coop_control.agent import AgentParams

    m, series = two_runs[0]
    assert set(m['agents']) == {'leader', 'follower'}
    for agent, entry in m['agents'].items():
        assert entry['mpc_state'] == AgentParams().mpc_state, (agent, entry)
        values = [*entry['com_acc_slope'].values(), *entry['com_acc_r2'].values(), entry['zmp_tracking_rmse_m'],
                  *entry['observer_w_rmse_ratio'].values()]
        assert all(v is not None and np.isfinite(v) for v in values), (agent, entry)
        commanded = series[f'commanded_{agent}']          # t, CoM acceleration, planned ZMP, w_hat (x, y each)
        assert len(commanded) >= 0.9 * DURATION_S / 0.01
        assert np.all(np.isfinite(commanded))
        assert np.ptp(commanded[:, 1:3], axis=0).min() > 0.01     # the commanded CoM acceleration moves
        assert np.abs(commanded[:, 5]).max() > 0.1                # the feed-forward w of the table's weight


def test_lockstep_runs_with_the_same_seed_give_the_same_follower_footsteps(two_runs):
    (_, a), (_, b) = two_runs
    steps_a, steps_b = a['landed_follower'], b['landed_follower']     # rows: x, y, yaw, foot, t_s
    assert len(steps_a) == len(steps_b) >= 6
    np.testing.assert_array_equal(steps_a[:, 3:], steps_b[:, 3:])      # same feet at the same ticks
    # same places, within the run-to-run spread of one process: rounding that depends on memory alignment (SIMD)
    # differs between two runs of the same code, and the loop amplifies it (CI: two runs 1.07 mm apart in one
    # follower footstep of 20, the follower's base 4.4 mm from the one-process run's; here 0.02-0.4 mm); a lost or
    # late tick shows in the feet and ticks compared exactly above
    np.testing.assert_allclose(steps_a[:, :2], steps_b[:, :2], atol=1e-2)
    np.testing.assert_allclose(steps_a[:, 2], steps_b[:, 2], atol=1e-2)


def test_one_process_runner_reproduces_the_three_process_run(two_runs, tmp_path):
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import load_scenario

    m = run_inprocess(load_scenario('s1'), DURATION_S, out=tmp_path)
    assert m['completed'], m['end_reason']
    ros = two_runs[0][1]
    local = np.load(tmp_path / 'timeseries.npz')
    n = min(len(ros['t']), len(local['t']))
    for agent in ('leader', 'follower'):
        gap = np.linalg.norm(ros[f'base_{agent}'][:n] - local[f'base_{agent}'][:n], axis=1)
        assert gap.max() < 1e-2, (agent, gap.max())     # the run-to-run spread (see the lockstep test)
        ros_cmd, local_cmd = ros[f'commanded_{agent}'], local[f'commanded_{agent}']
        k = min(len(ros_cmd), len(local_cmd))
        np.testing.assert_allclose(ros_cmd[:k, 0], local_cmd[:k, 0], atol=1e-6)
        # planned ZMP, w_hat: the closed loop plans from the measured state, so they carry the state's run-to-run
        # spread (the bases' bound above)
        np.testing.assert_allclose(ros_cmd[:k, 3:], local_cmd[:k, 3:], atol=1e-2)
