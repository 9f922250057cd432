"""The decentralized premise, read from the live ROS graph and the agent processes: the follower hears only its
own sensors, and neither agent imports the simulator (no coop_sim module, no MuJoCo)."""

from __future__ import annotations

import os
import pathlib
import subprocess

import pytest
from conftest import REPO_ROOT, spin_until, stop_processes

INSTALL = REPO_ROOT / 'ros2_ws' / 'install'


def _exe(package: str, name: str) -> str:
    return str(INSTALL / package / 'lib' / package / name)


AGENTS = ('leader', 'follower')


@pytest.fixture
def three_processes(ros_domain_id, tmp_path):
    """sim, leader and follower as separate processes, on this session's domain; each agent logs every module
    it imports (``PYTHONPROFILEIMPORTTIME``) to ``<tmp_path>/<agent>.stderr``."""
    from coop_control.robot_model import load_robot
    from coop_sim.coop_world import stance_distance_m
    from coop_sim.scenario import load_scenario

    leader_params = tmp_path / 'leader_params.yaml'
    load_scenario('s1').leader_params(stance_distance_m(load_robot('g1'))).to_yaml(leader_params)
    env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
    cmds = {
        'sim': [_exe('coop_sim', 'sim_node'), '--scenario', 's1', '--duration', '600', '--out', str(tmp_path),
                '--progress', '0'],
        'leader': [_exe('coop_leader', 'leader_node'), '--params', str(leader_params)],
        'follower': [_exe('coop_follower', 'follower_node')],
    }
    procs = {}
    for name, cmd in cmds.items():
        if name in AGENTS:
            with open(tmp_path / f'{name}.stderr', 'w') as stderr:
                procs[name] = subprocess.Popen(cmd, env=dict(env, PYTHONPROFILEIMPORTTIME='1'),
                                               stdout=subprocess.DEVNULL, stderr=stderr, start_new_session=True)
        else:
            procs[name] = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                           start_new_session=True)
    yield procs
    stop_processes(procs)


def _stderr(procs, name: str, tmp_path) -> str:
    if name in AGENTS:
        return (tmp_path / f'{name}.stderr').read_text()[-2000:]
    return procs[name].stderr.read().decode()[-2000:]


def _imported_modules(stderr_text: str) -> set[str]:
    """Module names from ``-X importtime`` lines (``import time: self | cumulative | name``)."""
    modules = set()
    for line in stderr_text.splitlines():
        if line.startswith('import time:') and line.count('|') == 2:
            modules.add(line.rsplit('|', 1)[1].strip())
    return modules


def test_follower_subscribes_only_to_its_own_namespace_and_clock(rclpy_context, executor, three_processes,
                                                                  tmp_path):
    import rclpy

    probe = rclpy.create_node('graph_probe', context=rclpy_context)
    executor.add_node(probe)

    def discovered() -> bool:
        names = set(probe.get_node_names_and_namespaces())
        return {('follower', '/follower'), ('leader', '/leader'), ('sim', '/')} <= names

    spin_until(executor, discovered, 90.0, 'sim, leader and follower nodes in the graph')
    # subscriptions appear shortly after the node itself
    spin_until(executor, lambda: len(probe.get_subscriber_names_and_types_by_node('follower', '/follower')) >= 3,
               30.0, 'the follower subscriptions')
    follower_subs = {t for t, _ in probe.get_subscriber_names_and_types_by_node('follower', '/follower')}
    leader_subs = {t for t, _ in probe.get_subscriber_names_and_types_by_node('leader', '/leader')}
    leader_topics = {t for t, _ in probe.get_publisher_names_and_types_by_node('leader', '/leader')} | leader_subs
    outside = sorted(t for t in follower_subs if not (t.startswith('/follower/') or t == '/clock'))
    assert not outside, f'the follower subscribes outside /follower/* and /clock: {outside}'
    assert {'/follower/sensors', '/clock', '/follower/fault'} == follower_subs   # its one sensor bundle a tick
    shared = sorted((leader_topics & follower_subs) - {'/clock'})
    assert not shared, f'the follower hears leader topics: {shared}'
    assert '/object/pose' not in follower_subs
    assert '/leader/sensors' in leader_subs     # the probe does see the leader: the check is not vacuous
    for name, proc in three_processes.items():
        assert proc.poll() is None, f'{name} exited early: {_stderr(three_processes, name, tmp_path)}'


def test_agent_processes_import_no_coop_sim_module_and_load_no_mujoco(rclpy_context, executor, three_processes,
                                                                       tmp_path):
    """The agents run from coop_control and coop_ros alone: once both have sent commands to the sim, neither
    process has imported a ``coop_sim`` module or mapped a MuJoCo library, while the sim process has."""
    import rclpy

    from coop_msgs.msg import JointCommand
    from coop_ros.qos import CONTROL_QOS

    probe = rclpy.create_node('edge_probe', context=rclpy_context)
    executor.add_node(probe)
    commands = dict.fromkeys(AGENTS, 0)
    for agent in AGENTS:
        probe.create_subscription(JointCommand, f'/{agent}/joint_command',
                                  lambda _msg, a=agent: commands.__setitem__(a, commands[a] + 1), CONTROL_QOS)
    spin_until(executor, lambda: min(commands.values()) >= 20, 180.0, 'joint commands from both agents')
    for name, proc in three_processes.items():
        assert proc.poll() is None, f'{name} exited early: {_stderr(three_processes, name, tmp_path)}'
    for agent in AGENTS:
        modules = _imported_modules((tmp_path / f'{agent}.stderr').read_text())
        assert 'coop_control.carrier_role' in modules and 'coop_ros.agent_node' in modules, f'{agent}: no import log'
        assert not sorted(m for m in modules if m == 'coop_sim' or m.startswith('coop_sim.')), agent
        assert not sorted(m for m in modules if m.split('.')[0] == 'mujoco'), agent
        maps = pathlib.Path(f'/proc/{three_processes[agent].pid}/maps').read_text()
        assert 'mujoco' not in maps.lower(), f'{agent} maps a MuJoCo library'
    assert 'mujoco' in pathlib.Path(f'/proc/{three_processes["sim"].pid}/maps').read_text().lower()
