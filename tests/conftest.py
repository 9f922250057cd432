"""Shared pytest fixtures: an isolated ROS 2 domain per test session and real rclpy contexts.

* ``ros_domain_id`` (session): a ROS_DOMAIN_ID of this test session's own, exported to the
  environment so subprocesses started by tests join the same domain, with discovery kept on
  localhost.
* ``rclpy_context``: a fresh :class:`rclpy.context.Context`, initialised on that domain and shut
  down after the test.
* ``executor``: a SingleThreadedExecutor on that context (the nodes a test adds are destroyed after).
* ``spin_until(executor, predicate, timeout_s)``: spin until the predicate holds or fail the test.
* ``stop_processes(procs)``: SIGINT every process a test started, SIGKILL what has not exited 15 s later.
"""

from __future__ import annotations

import os
import pathlib
import time
from collections.abc import Callable

import pytest

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]


def _pick_domain_id() -> int:
    # Fast DDS computes ports from the domain id; 1..100 is safe everywhere. A per-process value
    # keeps concurrent test sessions (two terminals, CI next to a developer run) apart.
    return 1 + os.getpid() % 100


@pytest.fixture(scope='session')
def ros_domain_id() -> int:
    domain = int(os.environ.get('COOP_TEST_DOMAIN_ID', _pick_domain_id()))
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return domain


@pytest.fixture
def rclpy_context(ros_domain_id):
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_domain_id)
    try:
        yield context
    finally:
        if context.ok():
            rclpy.shutdown(context=context)


@pytest.fixture
def executor(rclpy_context):
    from rclpy.executors import SingleThreadedExecutor

    ex = SingleThreadedExecutor(context=rclpy_context)
    try:
        yield ex
    finally:
        for node in list(ex.get_nodes()):
            ex.remove_node(node)
            node.destroy_node()
        ex.shutdown()


def spin_until(executor, predicate: Callable[[], bool], timeout_s: float = 10.0, what: str = 'condition') -> None:
    """Spin ``executor`` until ``predicate()`` is true; fail the test after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f'timed out after {timeout_s} s waiting for {what}')
        executor.spin_once(timeout_sec=0.05)


def stop_processes(procs: dict, grace_s: float = 15.0) -> None:
    """SIGINT each still running ``subprocess.Popen`` of ``procs`` (name -> process), then SIGKILL the ones that have
    not exited ``grace_s`` later."""
    import subprocess

    for p in procs.values():
        if p.poll() is None:
            p.send_signal(2)
    deadline = time.monotonic() + grace_s
    for p in procs.values():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def short_inprocess_run(out: pathlib.Path, name: str, duration_s: float):
    """``duration_s`` of the bundled scenario ``name`` in one process into ``out`` (timeseries.npz, metrics.json),
    the follower with its own parameter file; returns (scenario, metrics)."""
    os.environ.setdefault('MUJOCO_GL', 'egl')
    from coop_sim.agent_files import write_follower_params
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import load_scenario

    scenario = load_scenario(name)
    write_follower_params(scenario, out / 'follower_params.yaml')
    return scenario, run_inprocess(scenario, duration_s, out, out / 'follower_params.yaml')
