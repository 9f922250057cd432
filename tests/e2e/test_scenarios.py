"""Paper Simulations 2-4 in full (three processes, lockstep): their path, velocity and clearance targets."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from conftest import REPO_ROOT


def _run(name: str, out) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    env.setdefault('MUJOCO_GL', 'egl')
    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), name, '--out', str(out)],
                            env=env, capture_output=True, text=True, timeout=1800)
    assert (out / 'metrics.json').exists(), result.stderr[-3000:]
    return json.loads((out / 'metrics.json').read_text())


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """Each scenario runs once for all the tests of this module."""
    cache: dict[str, tuple[dict, object]] = {}

    def get(name: str):
        if name not in cache:
            out = tmp_path_factory.mktemp(name)
            cache[name] = (_run(name, out), out)
        return cache[name]

    return get


@pytest.mark.slow
@pytest.mark.parametrize('name', ['s2', 's3', 's4'])
def test_paper_scenario_completes(name, runs):
    from coop_sim.scenario import load_scenario

    m, out = runs(name)
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'leader': False, 'follower': False}
    assert m['grasp_kept']
    scenario = load_scenario(name)
    if scenario.obstacles:
        assert m['min_obstacle_clearance_m'] > 0.0, m['obstacle_clearance_by_agent_m']
        assert m['object_obstacle_clearance_m'] > 0.0, m.get('object_obstacle_clearance_t_s')
    for png in ('velocity.png', 'footsteps.png', 'snapshots.png'):
        assert (out / png).stat().st_size > 10_000, png


@pytest.mark.slow
@pytest.mark.parametrize('name', ['s2', 's3', 's4'])
def test_paper_scenario_object_path_within_15_cm(name, runs):
    m, _ = runs(name)
    assert m['object_path_rmse_m'] <= 0.15, m['object_path_rmse_m']


@pytest.mark.slow
def test_s4_the_bar_clears_the_protrusion_because_it_was_lifted(tmp_path):
    """The same run without the lift profile: the bar hits the protrusion (the obstacle is a real body)."""
    import yaml

    from coop_sim.scenario import scenario_path

    data = yaml.safe_load(scenario_path('s4').read_text())
    del data['leader']['lift_profile']
    data['name'] = 's4_without_lift'
    data['duration'] = 30.0
    path = tmp_path / 's4_without_lift.yaml'
    path.write_text(yaml.safe_dump(data))
    m = _run(str(path), tmp_path / 'out')
    assert m['object_obstacle_clearance_m'] <= 0.0, m
