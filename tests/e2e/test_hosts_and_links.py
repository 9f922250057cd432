"""Separate hosts and impaired links over ROS: s1 with every process in a network namespace of its own gives the
single-host run's footsteps, its messages cross the veth links, and nothing of the hosts is left after the run;
an impaired link over ROS gives the one-process run's counters and footsteps."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO_ROOT

DURATION_S = 4.0
# on the impaired link the follower is marginally stable: the two transports' round-off (1e-9 m by 0.8 s) grows about
# 100-fold every 0.3 s (measured: 1e-4 m at 2.9 s, 2 mm at 3.4 s); over 3 s the runs agree to under 0.1 mm
IMPAIRED_DURATION_S = 3.0
ENV = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')


def _run(out, *extra: str, duration_s: float = DURATION_S) -> tuple[dict, dict]:
    result = subprocess.run([sys.executable, str(REPO_ROOT / 'scripts' / 'run_scenario.py'), 's1', '--out', str(out),
                             '--duration', str(duration_s), '--no-snapshots', *extra],
                            env=ENV, capture_output=True, text=True, timeout=300)
    assert (out / 'metrics.json').exists(), result.stderr[-3000:]
    return json.loads((out / 'metrics.json').read_text()), np.load(out / 'timeseries.npz')


def _same_footsteps(a, b, agents=('leader', 'follower'), atol_m=2e-3, atol_s=1e-6, min_steps=4):
    for agent in agents:
        sa, sb = a[f'landed_{agent}'], b[f'landed_{agent}']          # rows: x, y, yaw, foot, t_s
        assert len(sa) == len(sb) >= min_steps, (agent, len(sa), len(sb))
        np.testing.assert_array_equal(sa[:, 3], sb[:, 3])           # the same feet
        np.testing.assert_allclose(sa[:, 4], sb[:, 4], atol=atol_s)  # landed at the same ticks
        np.testing.assert_allclose(sa[:, :2], sb[:, :2], atol=atol_m)


def _coop_links() -> str:
    return subprocess.run(['ip', '-o', 'link'], capture_output=True, text=True).stdout


@pytest.mark.slow       # about 40 s / 20 s: the default suite is at its 10-minute budget
def test_s1_on_separate_hosts_gives_the_single_host_footsteps_over_the_veth_links(tmp_path):
    from coop_sim.hosts import hosts_problem

    if (problem := hosts_problem()) is not None:
        pytest.skip(problem)
    m_hosts, hosts = _run(tmp_path / 'hosts', '--hosts')
    assert m_hosts['completed'], m_hosts['end_reason']
    m_single, single = _run(tmp_path / 'single', '--no-record')
    _same_footsteps(hosts, single)
    desc = json.loads((tmp_path / 'hosts' / 'hosts.json').read_text())
    assert set(desc['hosts']) == {'sim', 'record', 'leader', 'follower'}
    assert len({h['address'] for h in desc['hosts'].values()}) == 4
    # every tick's sensor bundles (about 1 kB each) left the sim on its veth link: no shared memory between hosts
    ticks = DURATION_S / 0.01
    assert desc['traffic']['sim']['tx_bytes'] > ticks * 2 * 1000, desc['traffic']
    for agent in ('leader', 'follower'):
        assert desc['traffic'][agent]['tx_bytes'] > ticks * 1000, desc['traffic']     # its joint commands
    assert desc['traffic']['record']['rx_bytes'] > ticks * 2 * 1000, desc['traffic']
    # the namespaces, links and bridge are gone
    names = subprocess.run(['ip', 'netns', 'list'], capture_output=True, text=True).stdout
    assert not any(h['netns'] in names for h in desc['hosts'].values())
    assert desc['bridge'] not in _coop_links()


def test_hosts_needs_root_and_says_so():
    """As an unprivileged user, --hosts stops before anything starts, with the reason."""
    import shutil

    if os.geteuid() != 0 or shutil.which('setpriv') is None:
        pytest.skip('needs root to drop to an unprivileged user')
    result = subprocess.run(['setpriv', '--reuid=65534', '--regid=65534', '--clear-groups', sys.executable, '-c',
                             'from coop_sim.hosts import hosts_problem; print(hosts_problem())'],
                            env=ENV, capture_output=True, text=True, timeout=60)
    assert '--hosts needs root' in result.stdout, result.stdout + result.stderr


@pytest.mark.slow       # about 40 s / 20 s: the default suite is at its 10-minute budget
def test_an_impaired_link_over_ros_gives_the_one_process_counters_and_footsteps(tmp_path):
    from coop_sim.inprocess import run_inprocess
    from coop_sim.network import LinkOption, scenario_with_links
    from coop_sim.scenario import load_scenario

    link = 'follower:10:2:3'      # 10 +- 2 ms one way (across period ends), 3 % loss: late, lost, stale, held
    m_ros, ros = _run(tmp_path / 'ros', '--no-record', '--link', link, duration_s=IMPAIRED_DURATION_S)
    scenario = scenario_with_links(load_scenario('s1'), [LinkOption.parse(link)])
    m_local = run_inprocess(scenario, IMPAIRED_DURATION_S, out=tmp_path / 'local')
    assert m_ros['network'] == m_local['network']
    follower = m_ros['network']['follower']
    for name in ('sensors_lost', 'sensors_stale', 'held_ticks', 'commands_lost', 'commands_late',
                 'command_held_periods'):
        assert follower[name] > 0, (name, follower)
    # the same run: under this link the follower mostly stands (held inputs, the servo hold), the leader walks
    local = np.load(tmp_path / 'local' / 'timeseries.npz')
    _same_footsteps(ros, local, min_steps=2)
    for agent in ('leader', 'follower'):
        n = min(len(ros[f'base_{agent}']), len(local[f'base_{agent}']))
        assert n >= 0.9 * IMPAIRED_DURATION_S / 0.01
        np.testing.assert_allclose(ros[f'base_{agent}'][:n], local[f'base_{agent}'][:n], atol=2e-3)
