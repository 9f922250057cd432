"""Monte Carlo: the random scenarios stay in the envelope and validate; the script writes its summary."""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
import yaml
from conftest import REPO_ROOT

from coop_sim.montecarlo import Envelope, random_scenario, success, summarize
from coop_sim.scenario import parse_scenario


def test_random_scenarios_validate_and_stay_in_the_envelope():
    env = Envelope()
    rng = np.random.default_rng(3)
    kinds = set()
    for i in range(200):
        data = random_scenario(rng, i, env)
        s = parse_scenario(data)
        rows = np.array(s.leader.velocity_profile)
        assert np.all(np.hypot(rows[:, 1], rows[:, 2]) <= env.max_speed_mps + 1e-9)
        assert np.all(np.abs(rows[:, 3]) <= env.max_yaw_rate_rps + 1e-9)
        assert env.mass_kg[0] <= s.object.mass_kg <= env.mass_kg[1]
        assert 0.0 <= s.sensors.force_noise_std_n <= env.max_force_noise_n
        kinds.add(s.object.kind)
        kinds.update('lateral' for r in rows if r[1] == 0.0 and r[2] != 0.0)
        kinds.update('curve' for r in rows if r[3] != 0.0)
    assert kinds == {'table', 'bar', 'lateral', 'curve'}
    # the same seed draws the same scenarios
    assert random_scenario(np.random.default_rng(7), 0) == random_scenario(np.random.default_rng(7), 0)


def test_random_n_carrier_scenarios_scale_the_mass_per_carrier_and_bound_the_far_carriers_sidestep():
    from coop_sim.montecarlo import heaviest_share
    from coop_sim.objects import OBJECTS

    env = Envelope()
    rng = np.random.default_rng(5)
    for i in range(40):
        carriers = 3 + i % 2
        data = random_scenario(rng, i, env, carriers)
        s = parse_scenario(data)
        assert len(s.robot_names) == carriers
        share = heaviest_share(data['carriers'])
        assert share == (0.5 if carriers == 3 else 0.25)
        # the most loaded carrier bears what one of the two-robot envelope does (half of 5-15 kg)
        assert 0.5 * env.mass_kg[0] - 1e-6 <= share * s.object.mass_kg <= 0.5 * env.mass_kg[1] + 1e-6
        far_m = max(float(np.hypot(*p.stance_xy)) for p in s.carrier_placements)
        yaw = np.abs(np.array(s.leader.velocity_profile)[:, 3])
        assert np.all(yaw * far_m <= env.lateral_speed_mps + 1e-3), (far_m, yaw)
        assert s.object.kind in OBJECTS


def test_summary_counts_successes_and_lists_failures():
    ok = {'completed': True, 'fallen': {'leader': False, 'follower': False}, 'grasp_kept': True,
          'object_path_rmse_m': 0.05, 'follower_velocity_rmse_mps': 0.02, 'realtime_factor': 2.0}
    fell = dict(ok, completed=False, fallen={'leader': True, 'follower': False}, end_reason='fall: leader')
    runs = [{'name': 'a', 'scenario': {}, 'metrics': ok}, {'name': 'b', 'scenario': {}, 'metrics': fell}]
    s = summarize(runs)
    assert (s['runs'], s['successes']) == (2, 1)
    assert s['failures'] == [{'name': 'b', 'end_reason': 'fall: leader', 'sim_time_s': None}]
    assert not success(fell) and success(ok)


def test_script_runs_short_scenarios_and_writes_the_summary(tmp_path):
    result = subprocess.run([str(REPO_ROOT / 'scripts' / 'monte_carlo.sh'), '--runs', '2', '--duration', '2.0',
                             '--out', str(tmp_path), '--seed', '5', '--mpc-state', 'observer', '--leader-feel'],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['runs'] == 2 and summary['seed'] == 5 and summary['mode'] == 'inprocess'
    assert summary['mpc_state'] == 'observer' and summary['leader_feel'] is True
    assert (tmp_path / 'summary.md').read_text().startswith('# Monte Carlo:')
    for i in range(2):
        metrics = json.loads((tmp_path / f'run_{i:03d}' / 'metrics.json').read_text())
        assert {a: m['mpc_state'] for a, m in metrics['agents'].items()} == {'leader': 'observer',
                                                                            'follower': 'observer'}
        scenario = yaml.safe_load((tmp_path / f'run_{i:03d}' / 'scenario.yaml').read_text())
        assert scenario['leader']['feel'] == {'enabled': True}
    bad = subprocess.run([str(REPO_ROOT / 'scripts' / 'monte_carlo.sh'), '--runs', '0', '--out', str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'Traceback' not in bad.stderr


def _summary_without_wall_clock(out):
    """The summary less the real-time factor (wall time), its floats rounded to 6 significant digits: two runs of
    one scenario agree to about 1e-9 m (solver round-off), not bit for bit."""
    summary = json.loads((out / 'summary.json').read_text())
    summary.pop('realtime_factor')

    def rounded(v):
        if isinstance(v, float):
            return float(f'{v:.6g}')
        if isinstance(v, dict):
            return {k: rounded(x) for k, x in v.items()}
        if isinstance(v, list):
            return [rounded(x) for x in v]
        return v
    return rounded(summary)


def _mc(*args, timeout=600):
    return subprocess.run([str(REPO_ROOT / 'scripts' / 'monte_carlo.sh'), *args], capture_output=True, text=True,
                          timeout=timeout)


def _children(pid: int) -> list[int]:
    import pathlib

    kids = []
    for task in pathlib.Path(f'/proc/{pid}/task').iterdir():
        kids += [int(c) for c in (task / 'children').read_text().split()]
    return kids


@pytest.mark.slow       # about 20 s: the default suite is at its 10-minute budget
def test_two_workers_give_the_serial_summary_and_a_killed_worker_resumes_without_rerunning(tmp_path):
    import os
    import signal
    import time

    batch = ['--runs', '4', '--duration', '1.0', '--seed', '11']
    serial = _mc(*batch, '--out', str(tmp_path / 'serial'), '--workers', '1')
    assert serial.returncode == 0, serial.stderr[-2000:]
    parallel = _mc(*batch, '--out', str(tmp_path / 'parallel'), '--workers', '2')
    assert parallel.returncode == 0, parallel.stderr[-2000:]
    assert _summary_without_wall_clock(tmp_path / 'parallel') == _summary_without_wall_clock(tmp_path / 'serial')
    assert _summary_without_wall_clock(tmp_path / 'serial')['successes'] == 4

    # a worker killed while the batch runs: the finished runs stay, --resume runs the rest, each run once
    out = tmp_path / 'killed'
    proc = subprocess.Popen([str(REPO_ROOT / 'scripts' / 'monte_carlo.sh'), '--runs', '6', '--duration', '1.0',
                             '--seed', '11', '--out', str(out), '--workers', '2'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not list(out.glob('run_*/result.json')) and time.monotonic() < deadline:
        time.sleep(0.2)
    finished_before = {p.parent.name for p in out.glob('run_*/result.json')}
    assert finished_before, 'no run finished'
    workers = [c for c in _children(proc.pid) if 'spawn' in pathlib_cmdline(c)]
    assert workers, 'no worker process found'
    os.kill(workers[0], signal.SIGKILL)
    _, err = proc.communicate(timeout=300)
    finished_before = {p.parent.name for p in out.glob('run_*/result.json')}
    assert proc.returncode == 1 and '--resume' in err, err[-2000:]
    assert len(finished_before) < 6
    resumed = _mc('--resume', str(out), '--workers', '2')
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    assert f'{len(finished_before)} of 6 runs already finished' in resumed.stderr
    for i in range(6):
        attempts = (out / f'run_{i:03d}' / 'attempts.log').read_text().splitlines()
        # a finished run is never started again; a run that the kill interrupted was started twice at most
        assert len(attempts) == (1 if f'run_{i:03d}' in finished_before else len(attempts)) and len(attempts) <= 2
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['runs'] == 6 and summary['planned_runs'] == 6 and summary['successes'] == 6
    # the same seed draws the same first four scenarios as the serial batch above: the same results
    for i in range(4):
        killed = json.loads((out / f'run_{i:03d}' / 'result.json').read_text())
        serial_run = json.loads((tmp_path / 'serial' / f'run_{i:03d}' / 'result.json').read_text())
        assert killed['scenario'] == serial_run['scenario']
        for key in ('end_reason', 'object_path_rmse_m', 'follower_velocity_rmse_mps', 'max_follower_hand_force_n'):
            a, b = killed['metrics'].get(key), serial_run['metrics'].get(key)
            assert a == b or (isinstance(a, float) and abs(a - b) <= 1e-6 * max(abs(b), 1e-9)), (i, key, a, b)


def pathlib_cmdline(pid: int) -> str:
    try:
        with open(f'/proc/{pid}/cmdline', 'rb') as f:
            return f.read().replace(b'\0', b' ').decode()
    except OSError:
        return ''


def test_dask_cluster_of_two_workers_gives_the_serial_summary(tmp_path):
    """--scheduler on a local Dask cluster of two worker processes started here (the optional extra)."""
    import pytest

    distributed = pytest.importorskip('distributed', reason='the optional cluster extra (requirements-cluster.txt) '
                                                            'is not installed')
    batch = ['--runs', '3', '--duration', '1.0', '--seed', '4']
    serial = _mc(*batch, '--out', str(tmp_path / 'serial'), '--workers', '1')
    assert serial.returncode == 0, serial.stderr[-2000:]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        result = _mc(*batch, '--out', str(tmp_path / 'dask'), '--scheduler', cluster.scheduler_address)
    assert result.returncode == 0, result.stderr[-2000:]
    assert _summary_without_wall_clock(tmp_path / 'dask') == _summary_without_wall_clock(tmp_path / 'serial')


def test_bad_batch_arguments_are_one_line_errors(tmp_path):
    for args, text in ((['--resume', str(tmp_path)], 'no batch.json'),
                       (['--runs', '2', '--out', str(tmp_path), '--workers', '0'], '--workers'),
                       (['--runs', '2'], '--runs and --out are required'),
                       (['--resume', str(tmp_path), '--mpc-state', 'observer'], 'no --runs, --out, --mpc-state'),
                       (['--resume', str(tmp_path), '--leader-feel'], 'or --leader-feel')):
        bad = _mc(*args, timeout=60)
        assert bad.returncode == 2 and text in bad.stderr and 'Traceback' not in bad.stderr, bad.stderr


def test_n_carrier_layouts_pivot_at_the_far_end_only():
    """The followers at the far end turn about the object's middle on a gait-cycle mean of Delta theta; the one
    beside the leader about its own feet (the paper's follower). Checked on what each follower's own file gets."""
    from coop_sim.agent_files import follower_config
    from coop_sim.montecarlo import carrier_layout
    from coop_sim.objects import OBJECTS

    rng = np.random.default_rng(11)
    seen = set()
    for i in range(12):
        data = random_scenario(rng, i, Envelope(), 3 + i % 2)
        s = parse_scenario(data)
        geometry = OBJECTS[s.object.kind]
        leader_side = data['carriers'][0]['grasp'][geometry.grasp_key]
        for entry, name in zip(data['carriers'][1:], s.robot_names[1:], strict=True):
            planner = follower_config(s, name).planner
            if entry['grasp'][geometry.grasp_key] == leader_side:
                seen.add('beside the leader')
                assert not planner.pivot_regular_grasp
            else:
                seen.add('far end')
                assert planner.pivot_regular_grasp
                assert planner.pivot_beyond_grasp_m == 0.5 * geometry.length_m
                assert planner.pivot_window_steps == 2
    assert seen == {'beside the leader', 'far end'}
    assert [c['grasp'] for c in carrier_layout(4, 'stretcher')][:2] == [{'handle': 'front', 'at': -0.25},
                                                                         {'handle': 'front', 'at': 0.25}]


def test_n_carrier_followers_together_present_the_pairs_horizontal_admittance():
    """The followers hold the object in parallel: in each layout their x, y damping and stiffness (as each one's own
    file gets them) add up to the paper's follower's, z and the masses are the paper's; no team without a follower."""
    import pytest

    from coop_control.admittance import FOLLOWER_ADMITTANCE
    from coop_sim.agent_files import follower_config
    from coop_sim.montecarlo import team_admittance

    paper = FOLLOWER_ADMITTANCE
    rng = np.random.default_rng(1)
    seen = set()
    for i in range(8):
        carriers = 3 + i % 2
        s = parse_scenario(random_scenario(rng, i, Envelope(), carriers))
        seen.add((carriers, s.object.kind))
        gains = [follower_config(s, name).admittance for name in s.follower_names]
        assert len(gains) == carriers - 1
        for field in ('damping_nspm', 'stiffness_npm'):
            total = np.sum([getattr(g, field) for g in gains], axis=0)
            np.testing.assert_allclose(total[:2], np.array(getattr(paper, field))[:2], rtol=1e-9)
            for g in gains:
                assert getattr(g, field)[2] == getattr(paper, field)[2]
        assert all(g.mass_kg == paper.mass_kg for g in gains)
    assert seen == {(3, 'long_table'), (4, 'long_table'), (4, 'stretcher')}
    with pytest.raises(ValueError, match='at least one follower'):
        team_admittance(0)
