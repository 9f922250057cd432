"""The figure code (coop_sim.plots) on a short real in-process run: footsteps, velocity, snapshots."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT


@pytest.fixture(scope='module')
def short_run(tmp_path_factory):
    """2 s of s4 in one process (bar, obstacles, lift profile), the follower with its own params file."""
    os.environ.setdefault('MUJOCO_GL', 'egl')
    from coop_sim.agent_files import write_follower_params
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import load_scenario

    out = tmp_path_factory.mktemp('short_s4')
    scenario = load_scenario('s4')
    write_follower_params(scenario, out / 'follower_params.yaml')
    metrics = run_inprocess(scenario, 2.0, out, out / 'follower_params.yaml')
    return scenario, out, metrics


def test_short_run_saves_snapshots_and_the_bar_obstacle_distance(short_run):
    scenario, out, metrics = short_run
    d = np.load(out / 'timeseries.npz')
    assert len(d['snapshot_t']) == 5                           # 0, 0.5, ..., 2.0 s
    assert d['snapshot_qpos'].shape[0] == 5 and d['snapshot_qpos'].shape[1] > 70
    assert np.all(np.diff(d['snapshot_t']) > 0.49)
    assert len(d['object_obstacle_distance']) == len(d['t'])
    # the unlifted bar's underside (0.775 m) over the 0.65 m wall: about 0.125 m
    assert 0.08 < metrics['object_obstacle_clearance_m'] < 0.16


def _png_ok(path, min_bytes):
    import matplotlib.image as mpimg

    assert path.stat().st_size > min_bytes
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 200 and img.shape[1] > 200
    assert float(np.std(img[..., :3])) > 0.02, 'a blank image'


def test_run_figures_writes_non_trivial_pngs(short_run):
    from coop_sim.plots import run_figures

    scenario, out, _ = short_run
    status = run_figures(out, scenario)
    assert status == {'velocity.png': 'ok', 'footsteps.png': 'ok', 'observer.png': 'ok', 'snapshots.png': 'ok'}, status
    _png_ok(out / 'velocity.png', 10_000)
    _png_ok(out / 'observer.png', 10_000)
    _png_ok(out / 'footsteps.png', 10_000)
    _png_ok(out / 'snapshots.png', 50_000)


def test_footsteps_figure_takes_explicit_steps_as_from_a_recording(short_run, tmp_path):
    from coop_sim.plots import footsteps_figure

    scenario, out, _ = short_run
    d = dict(np.load(out / 'timeseries.npz'))
    steps = {a: d[f'landed_{a}'][:, :4] for a in ('leader', 'follower')}
    series = {'t': d['t'], 'object': d['object']}          # what series_from_recording rebuilds from an MCAP
    footsteps_figure(series, tmp_path / 'f.png', steps=steps, obstacles=scenario.obstacles)
    _png_ok(tmp_path / 'f.png', 10_000)


def test_run_all_report_has_one_row_per_scenario_and_links_the_figures(short_run, tmp_path):
    import json

    from coop_sim.plots import run_figures
    from coop_sim.scenario_report import report_md, row_of

    scenario, out, _ = short_run
    run_figures(out, scenario, snapshots=False)
    metrics = json.loads((out / 'metrics.json').read_text())
    row = row_of(out.name, metrics, 12.0, out.parent)
    missing = row_of('s9', None, 1.0, tmp_path, note='wall-clock limit 10 s')
    text = report_md([row, missing], 'in process')
    table = [line for line in text.splitlines() if line.startswith(f'| {out.name} |') or line.startswith('| s9 |')]
    assert len(table) == 2
    assert f'[velocity]({out.name}/velocity.png)' in table[0]
    assert f'{metrics["object_path_rmse_m"]:.3f}' in table[0]
    assert '| no | wall-clock limit 10 s |' in table[1]


def test_run_all_scenarios_help():
    import subprocess

    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_all_scenarios.py'), '--help'],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0 and '--out' in result.stdout and 'report.md' in result.stdout
