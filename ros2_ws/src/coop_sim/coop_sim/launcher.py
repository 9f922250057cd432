"""Launch a scenario as separate processes: sim, leader (a robot leader only), one per follower, the recorder.

ROS-free: it starts the installed executables, each in a session of its own on a ROS domain of its own
with discovery limited to this machine, and stops every one of them on exit or interrupt (no orphans).
Each follower runs in its own namespace (``/follower``, or ``/follower_1``, ... with more) from its own
parameter file (:mod:`coop_sim.agent_files`); the sim writes ``metrics.json``
and ``timeseries.npz`` into the output directory, the recorder ``run.mcap`` with the 3D scene (and, asked for,
the live view), ``processes.json`` holds each command line. A
``leader_crash`` or ``follower_crash`` fault stops that agent's own process (the sim tells it on
``/<agent>/fault``); the launcher reports it. With ``hosts`` each process runs on a host of its own
(:mod:`coop_sim.hosts`: a network namespace on the run's bridge, DDS over UDP on its subnet); with link faults in
the scenario the agents run their control timer (``--control-timer``, :mod:`coop_sim.network`).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

from coop_control.robot_model import load_robot
from coop_sim.agent_files import LEADER_PARAMS_FILE, params_file, write_follower_params, write_leader_params
from coop_sim.faults import crashed_agent
from coop_sim.live_view import DEFAULT_HOST
from coop_sim.network import has_link_faults
from coop_sim.scenario import SCENARIO_ATTACHMENT, Scenario

EXPECTED_EXITS = (0, -signal.SIGINT, -signal.SIGKILL)      # a clean end, the launcher's stop, a crash fault


def executable(package: str, name: str) -> str:
    """The installed executable ``name`` of ``package`` (``<prefix>/lib/<package>/<name>``)."""
    from ament_index_python.packages import get_package_prefix

    return str(pathlib.Path(get_package_prefix(package)) / 'lib' / package / name)


def record_available() -> bool:
    try:
        return pathlib.Path(executable('coop_sim', 'record_node')).exists()
    except LookupError:
        return False


@dataclasses.dataclass(frozen=True)
class LaunchOptions:
    """How to run the processes (``scripts/run_scenario.sh``'s options)."""

    duration_s: float | None = None
    realtime: bool = False
    free_run: bool = False
    record: bool = True
    domain_id: int | None = None
    follower_params: pathlib.Path | None = None   # every follower's parameter file (None: each its own, written)
    timeout_s: float = 1800.0
    task_topic: bool = False
    live_port: int | None = None          # serve the live view (record_node --live) on this port; None: off
    live_host: str = DEFAULT_HOST
    timing: bool = False                  # every node saves the parts of its ticks to out/<name>_timing.npz
    hosts: bool = False                   # each process on a host of its own (coop_sim.hosts: netns, veth, bridge)
    mpc_state: str | None = None          # every robot agent's AgentParams.mpc_state (None: the agents' default)


def process_env(domain_id: int | None) -> dict[str, str]:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain_id if domain_id is not None else 101 + os.getpid() % 100)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('OMP_NUM_THREADS', '1')
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    return env


def sim_command(scenario: Scenario, out: pathlib.Path, options: LaunchOptions) -> list[str]:
    cmd = [executable('coop_sim', 'sim_node'), '--scenario', str(scenario.source), '--out', str(out)]
    if options.duration_s is not None:
        cmd += ['--duration', str(options.duration_s)]
    if options.realtime:
        cmd.append('--realtime')
    if options.free_run:
        cmd.append('--free-run')
    if options.task_topic:
        cmd.append('--task-topic')
    return cmd + timing_args(out, 'sim', options)


def timing_args(out: pathlib.Path, name: str, options: LaunchOptions) -> list[str]:
    """``--timing out/<name>_timing.npz`` when the run's nodes save their tick timing (``scripts/bench.sh --ros``)."""
    return ['--timing', str(timing_file(out, name))] if options.timing else []


def timing_file(out: pathlib.Path, name: str) -> pathlib.Path:
    return out / f'{name}_timing.npz'


def record_command(scenario: Scenario, out: pathlib.Path, options: LaunchOptions) -> list[str]:
    """The recorder: every topic and the 3D scene into ``out/run.mcap``, log times from /clock, the scenario file
    attached (what scripts/render.sh rebuilds the world from); the live view."""
    cmd = [executable('coop_sim', 'record_node'), str(out / 'run.mcap'), '--force', '--clock', 'sim',
           '--scene', str(scenario.source), '--attach', f'{SCENARIO_ATTACHMENT}={scenario.source}']
    if options.live_port is not None:
        cmd += ['--live', '--live-host', options.live_host, '--live-port', str(options.live_port)]
    return cmd


def crash_faults(scenario: Scenario) -> dict[str, str]:
    """Agent -> the scenario's fault kind that stops its process."""
    return {crashed_agent(f): f.kind for f in scenario.faults if crashed_agent(f) is not None}


class ScenarioProcesses:
    """The processes of one run; logs in ``out/<name>.log`` (the sim's output goes to stderr)."""

    def __init__(self, scenario: Scenario, out: pathlib.Path, options: LaunchOptions):
        self.scenario, self.out, self.options = scenario, out, options
        self.env = process_env(options.domain_id)
        self.procs: list[tuple[str, subprocess.Popen]] = []
        self.commands: dict[str, list[str]] = {}
        self.logs = {}
        self._reported: set[str] = set()
        self.hosts = None          # coop_sim.hosts.Hosts while the run has separate hosts

    def host_names(self) -> list[str]:
        """The run's processes: the sim, the recorder (when recording), the leader robot, every follower."""
        names = ['sim']
        if self.options.record and record_available():
            names.append('record')
        if self.scenario.leader.kind == 'robot':
            names.append('leader')
        return names + list(self.scenario.follower_names)

    def on_host(self, name: str, cmd: list[str]) -> list[str]:
        return cmd if self.hosts is None else self.hosts.command(name, cmd)

    def start(self, name: str, cmd: list[str]) -> None:
        self.commands[name] = cmd
        self.logs[name] = open(self.out / f'{name}.log', 'w')   # noqa: SIM115 - closed in stop_all
        self.procs.append((name, subprocess.Popen(self.on_host(name, cmd), env=self.env, stdout=self.logs[name],
                                                  stderr=subprocess.STDOUT, start_new_session=True)))

    def check_exits(self) -> None:
        """Report, once each, the agent processes that have ended."""
        crashes = crash_faults(self.scenario)
        for name, p in self.procs:
            if name == 'sim' or name in self._reported or p.poll() is None:
                continue
            if p.returncode == -signal.SIGKILL and name in crashes:
                print(f'run_scenario: {name} process killed ({crashes[name]} fault)', file=sys.stderr)
                self._reported.add(name)
            elif p.returncode not in EXPECTED_EXITS:
                print(f'run_scenario: {name} exited with {p.returncode} (see {self.out}/{name}.log)', file=sys.stderr)
                self._reported.add(name)

    def stop_all(self) -> None:
        for _, p in self.procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        deadline = time.monotonic() + 10
        for _, p in self.procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
        for f in self.logs.values():
            f.close()

    def run(self) -> int:
        """Start every process (each on a host of its own with ``options.hosts``), forward the sim's output until it
        exits; returns its exit status (130: interrupted)."""
        if not self.options.hosts:
            return self._run()
        from coop_sim.hosts import Hosts, dds_environment, write_fastdds_profile

        with Hosts(self.host_names()) as hosts:
            self.hosts = hosts
            self.env.update(dds_environment(write_fastdds_profile(self.out / 'fastdds_hosts.xml')))
            (self.out / 'hosts.json').write_text(json.dumps(hosts.description(), indent=1))
            try:
                return self._run()
            finally:
                description = hosts.description()
                description['traffic'] = hosts.traffic()
                (self.out / 'hosts.json').write_text(json.dumps(description, indent=1))
                self.hosts = None

    def _run(self) -> int:
        scenario, out, options = self.scenario, self.out, self.options
        follower_params = {n: options.follower_params or write_follower_params(scenario, out / params_file(n), n)
                           for n in scenario.follower_names}
        sim_cmd = sim_command(scenario, out, options)
        wall0 = time.monotonic()
        try:
            if options.record and record_available():
                # log times from /clock; the sim waits for the recorder before its first tick (nothing is missed)
                self.start('record', record_command(scenario, out, options))
                sim_cmd += ['--wait-for-subscriber', 'record']
            # over impaired links (coop_sim.network) every agent ticks each period, on held inputs when none came
            timer = ['--control-timer'] if has_link_faults(scenario) else []
            timer += ['--mpc-state', options.mpc_state] if options.mpc_state else []
            if scenario.leader.kind == 'robot':
                leader_file = write_leader_params(scenario, load_robot('g1'), out / LEADER_PARAMS_FILE)
                self.start('leader', [executable('coop_leader', 'leader_node'), '--params', str(leader_file)]
                           + (['--task-topic'] if options.task_topic else []) + timer
                           + timing_args(out, 'leader', options))
            # the same follower whatever leads and however many carry: no argument tells it who else holds the object
            for name, path in follower_params.items():
                self.start(name, [executable('coop_follower', 'follower_node'), '--params', str(path)]
                           + ([] if name == 'follower' else ['--namespace', name]) + timer
                           + timing_args(out, name, options))
            self.commands['sim'] = sim_cmd
            (out / 'processes.json').write_text(json.dumps(self.commands, indent=1))
            sim = subprocess.Popen(self.on_host('sim', sim_cmd), env=self.env, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True,
                                   start_new_session=True)
            self.procs.append(('sim', sim))
            for line in sim.stdout:
                sys.stderr.write(line)
                sys.stderr.flush()
                self.check_exits()
                if time.monotonic() - wall0 > options.timeout_s:
                    print('run_scenario: wall-clock limit reached', file=sys.stderr)
                    break
            rc = sim.wait()
            self.check_exits()
        except KeyboardInterrupt:
            print('run_scenario: interrupted, stopping every process', file=sys.stderr)
            rc = 130
        finally:
            self.stop_all()
        return rc


def launch_scenario(scenario: Scenario, out: pathlib.Path, options: LaunchOptions | None = None) -> int:
    """Run ``scenario`` as separate processes into ``out``; returns the sim's exit status."""
    out.mkdir(parents=True, exist_ok=True)
    return ScenarioProcesses(scenario, out, options or LaunchOptions()).run()
