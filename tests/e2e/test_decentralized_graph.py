"""The decentralized premise, read from the live ROS graph: the follower hears only its own sensors."""

from __future__ import annotations

import os
import subprocess
import time

import pytest
from conftest import REPO_ROOT, spin_until

INSTALL = REPO_ROOT / 'ros2_ws' / 'install'


def _exe(package: str, name: str) -> str:
    return str(INSTALL / package / 'lib' / package / name)


@pytest.fixture
def three_processes(ros_domain_id, tmp_path):
    """sim, leader and follower as separate processes, on this session's domain."""
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    cmds = {
        'sim': [_exe('coop_sim', 'sim_node'), '--scenario', 's1', '--duration', '600', '--out', str(tmp_path),
                '--progress', '0'],
        'leader': [_exe('coop_leader', 'leader_node'), '--scenario', 's1'],
        'follower': [_exe('coop_follower', 'follower_node')],
    }
    procs = {name: subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                    start_new_session=True) for name, cmd in cmds.items()}
    yield procs
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(2)
    deadline = time.monotonic() + 15
    for p in procs.values():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_follower_subscribes_only_to_its_own_namespace_and_clock(rclpy_context, executor, three_processes):
    import rclpy

    probe = rclpy.create_node('graph_probe', context=rclpy_context)
    executor.add_node(probe)

    def discovered() -> bool:
        names = set(probe.get_node_names_and_namespaces())
        return {('follower', '/follower'), ('leader', '/leader'), ('sim', '/')} <= names

    spin_until(executor, discovered, 90.0, 'sim, leader and follower nodes in the graph')
    # subscriptions appear shortly after the node itself
    spin_until(executor, lambda: len(probe.get_subscriber_names_and_types_by_node('follower', '/follower')) >= 5,
               30.0, 'the follower subscriptions')
    follower_subs = {t for t, _ in probe.get_subscriber_names_and_types_by_node('follower', '/follower')}
    leader_subs = {t for t, _ in probe.get_subscriber_names_and_types_by_node('leader', '/leader')}
    leader_topics = {t for t, _ in probe.get_publisher_names_and_types_by_node('leader', '/leader')} | leader_subs
    outside = sorted(t for t in follower_subs if not (t.startswith('/follower/') or t == '/clock'))
    assert not outside, f'the follower subscribes outside /follower/* and /clock: {outside}'
    assert {'/follower/joint_states', '/follower/odom', '/follower/wrench/left', '/follower/wrench/right',
            '/clock'} <= follower_subs
    shared = sorted((leader_topics & follower_subs) - {'/clock'})
    assert not shared, f'the follower hears leader topics: {shared}'
    assert '/object/pose' not in follower_subs
    assert '/leader/joint_states' in leader_subs     # the probe does see the leader: the check is not vacuous
    for name, proc in three_processes.items():
        assert proc.poll() is None, f'{name} exited early: {proc.stderr.read().decode()[-2000:]}'
