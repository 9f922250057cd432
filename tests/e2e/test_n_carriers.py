"""More than two carriers: every follower hears only its own namespace and /clock; a short three-carrier run over
separate processes (one per follower) keeps every robot up and every grasp, and moves both followers with the
leader; the full n3 and n4 scenarios meet the issue's figures (slow)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT, spin_until, stop_processes

INSTALL = REPO_ROOT / 'ros2_ws' / 'install'


def _env() -> dict:
    """The environment now (the session's ROS_DOMAIN_ID is exported by the ros_domain_id fixture)."""
    return dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')

FOLLOWERS = ('follower_1', 'follower_2')


def _exe(package: str, name: str) -> str:
    return str(INSTALL / package / 'lib' / package / name)


@pytest.fixture
def four_processes(ros_domain_id, tmp_path):
    """sim, leader and two followers of n3_long_table, each follower from its own file in its own namespace."""
    from coop_control.robot_model import load_robot
    from coop_sim.agent_files import params_file, write_follower_params, write_leader_params
    from coop_sim.scenario import load_scenario

    scenario = load_scenario('n3_long_table')
    leader = write_leader_params(scenario, load_robot('g1'), tmp_path / 'leader_params.yaml')
    cmds = {'sim': [_exe('coop_sim', 'sim_node'), '--scenario', 'n3_long_table', '--duration', '600', '--out',
                    str(tmp_path), '--progress', '0'],
            'leader': [_exe('coop_leader', 'leader_node'), '--params', str(leader)]}
    for name in FOLLOWERS:
        path = write_follower_params(scenario, tmp_path / params_file(name), name)
        cmds[name] = [_exe('coop_follower', 'follower_node'), '--params', str(path), '--namespace', name]
    procs = {n: subprocess.Popen(c, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                 start_new_session=True) for n, c in cmds.items()}
    yield procs
    stop_processes(procs)


def test_every_follower_subscribes_only_to_its_own_namespace_and_clock(rclpy_context, executor, four_processes):
    import rclpy

    probe = rclpy.create_node('graph_probe', context=rclpy_context)
    executor.add_node(probe)
    wanted = {('leader', '/leader'), ('sim', '/')} | {('follower', f'/{f}') for f in FOLLOWERS}
    seen: set = set()

    def discovered() -> bool:
        seen.update(probe.get_node_names_and_namespaces())
        return wanted <= seen

    spin_until(executor, discovered, 90.0, 'sim, leader and both follower nodes in the graph')
    for f in FOLLOWERS:
        spin_until(executor, lambda f=f: len(probe.get_subscriber_names_and_types_by_node('follower', f'/{f}')) >= 3,
                   30.0, f'the {f} subscriptions')
    subs = {f: {t for t, _ in probe.get_subscriber_names_and_types_by_node('follower', f'/{f}')} for f in FOLLOWERS}
    for f, topics in subs.items():
        outside = sorted(t for t in topics if not (t.startswith(f'/{f}/') or t == '/clock'))
        assert not outside, f'{f} subscribes outside /{f}/* and /clock: {outside}'
        assert {f'/{f}/sensors', f'/{f}/fault', '/clock'} == topics      # its own sensor bundle a tick
    assert subs['follower_1'] & subs['follower_2'] == {'/clock'}
    for name, proc in four_processes.items():
        assert proc.poll() is None, f'{name} exited early'


def _run_scenario(name: str, out, *args: str) -> dict:
    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), name, '--out', str(out),
                             '--no-record', *args], env=_env(), capture_output=True, text=True, timeout=1800)
    assert (out / 'metrics.json').exists(), result.stderr[-3000:]
    return json.loads((out / 'metrics.json').read_text())


def test_short_three_carrier_run_over_processes(tmp_path):
    m = _run_scenario('n3_long_table', tmp_path, '--duration', '5')
    assert m['completed'], m['end_reason']
    assert m['fallen'] == {'leader': False, 'follower_1': False, 'follower_2': False}
    assert m['grasp_kept']
    processes = json.loads((tmp_path / 'processes.json').read_text())
    assert set(processes) == {'sim', 'leader', *FOLLOWERS}
    assert processes['follower_2'][-2:] == ['--namespace', 'follower_2']
    series = np.load(tmp_path / 'timeseries.npz')
    for f in FOLLOWERS:       # the leader walks +x: each follower's base went the same way by more than 5 cm
        assert m['followers'][f]['base_displacement_m'][0] > 0.05, m['followers'][f]
        assert len(series[f'landed_{f}']) >= 4
    assert m['follower_velocity_rmse_mps'] == max(v['velocity_rmse_mps'] for v in m['followers'].values())
    # the figures: a velocity row and a footsteps panel for every follower
    from coop_sim.plots import footsteps_plot, velocity_plot

    assert (tmp_path / 'velocity.png').exists() and (tmp_path / 'footsteps.png').exists()
    titles = [ax.get_title() for ax in velocity_plot(tmp_path / 'timeseries.npz').axes]
    assert [t for t in titles if t.endswith('forward (gait-cycle window)')] == [f'{f}: forward (gait-cycle window)'
                                                                               for f in FOLLOWERS]
    panels = [ax.get_title() for ax in footsteps_plot(tmp_path / 'timeseries.npz').axes]
    assert panels == [f'{f}: footsteps' for f in FOLLOWERS]


@pytest.mark.slow
@pytest.mark.parametrize('name', ['n3_long_table', 'n4_stretcher'])
def test_n_carrier_scenario_meets_the_issues_figures(name, tmp_path):
    m = _run_scenario(name, tmp_path)
    assert m['completed'], m['end_reason']
    assert not any(m['fallen'].values()) and m['grasp_kept']
    assert m['object_path_rmse_m'] <= 0.15
    for f, v in m['followers'].items():
        assert v['velocity_rmse_mps'] <= 0.04, (f, v)
        assert v['min_obstacle_clearance_m'] is None or v['min_obstacle_clearance_m'] > 0.0, (f, v)
