"""Run a scenario headless: sim, leader and follower as separate processes, then metrics and plots.

Usage: scripts/run_scenario.sh SCENARIO --out DIR [--duration S] [--no-record] [--realtime | --free-run]

SCENARIO is a bundled name (s1, ...) or a YAML path. The processes get a ROS domain of their own
and discovery limited to this machine; all of them are stopped on exit or Ctrl-C (no orphans).
Writes DIR/metrics.json, DIR/timeseries.npz, DIR/run.mcap (through record_node, when available),
DIR/velocity.png, DIR/footsteps.png, DIR/snapshots.png (scripts/plots.py) and DIR/processes.json (the
command line of every process started).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
INSTALL = ROOT / 'ros2_ws' / 'install'


def executable(package: str, name: str) -> str:
    return str(INSTALL / package / 'lib' / package / name)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='run_scenario.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('scenario', help='bundled scenario name (s1, ...) or YAML path')
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    p.add_argument('--duration', type=float, default=None, help='override the scenario duration (s)')
    p.add_argument('--realtime', action='store_true',
                   help='lockstep paced to the wall clock (never faster than real time; slips when the agents lag)')
    p.add_argument('--free-run', action='store_true',
                   help='sim advances on the wall clock without waiting for commands (timing stress test)')
    p.add_argument('--no-record', action='store_true', help='do not record run.mcap')
    p.add_argument('--no-snapshots', action='store_true', help='skip snapshots.png (the offscreen render)')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID (default: from the process id)')
    p.add_argument('--follower-params', type=pathlib.Path, default=None, help="the follower's own YAML")
    p.add_argument('--timeout', type=float, default=1800.0, help='wall-clock limit of the whole run (s)')
    p.add_argument('--task-topic', action='store_true',
                   help="the leader robot takes its task from /leader/cmd_vel (scripts/teleop.sh leader)")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    sys.path.insert(0, str(ROOT / 'ros2_ws' / 'src' / 'coop_sim'))
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'run_scenario: {exc}', file=sys.stderr)
        return 2
    if args.realtime and args.free_run:
        print('run_scenario: --realtime and --free-run exclude each other', file=sys.stderr)
        return 2
    if args.duration is not None and not args.duration > 0:
        print('run_scenario: --duration must be positive', file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(args.domain_id if args.domain_id is not None else 101 + os.getpid() % 100)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('OMP_NUM_THREADS', '1')
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    follower_params = args.follower_params
    if follower_params is None:
        follower_params = args.out / 'follower_params.yaml'
        write_follower_params(scenario, follower_params)
    procs: list[tuple[str, subprocess.Popen]] = []
    logs = {}

    commands: dict[str, list[str]] = {}

    def start(name: str, cmd: list[str]) -> None:
        commands[name] = cmd
        logs[name] = open(args.out / f'{name}.log', 'w')   # noqa: SIM115 - closed in the finally below
        procs.append((name, subprocess.Popen(cmd, env=env, stdout=logs[name], stderr=subprocess.STDOUT,
                                             start_new_session=True)))

    def stop_all() -> None:
        for _, p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        deadline = time.monotonic() + 10
        for _, p in procs:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()

    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    sim_cmd = [executable('coop_sim', 'sim_node'), '--scenario', str(scenario.source), '--out', str(args.out)]
    if args.duration is not None:
        sim_cmd += ['--duration', str(args.duration)]
    if args.realtime:
        sim_cmd.append('--realtime')
    if args.free_run:
        sim_cmd.append('--free-run')
    rc = 1
    wall0 = time.monotonic()
    try:
        if not args.no_record and record_available():
            # log times from /clock; the sim waits for the recorder before its first tick (nothing is missed)
            start('record', [executable('coop_sim', 'record_node'), str(args.out / 'run.mcap'), '--force',
                             '--clock', 'sim'])
            sim_cmd += ['--wait-for-subscriber', 'record']
        if scenario.leader.kind == 'robot':
            leader_params = args.out / 'leader_params.yaml'
            write_leader_params(scenario, leader_params)
            start('leader', [executable('coop_leader', 'leader_node'), '--params', str(leader_params)]
                  + (['--task-topic'] if args.task_topic else []))
        # the same follower whatever leads: no argument tells it whether a robot or a human is on the other side
        start('follower', [executable('coop_follower', 'follower_node'), '--params', str(follower_params)])
        commands['sim'] = sim_cmd
        (args.out / 'processes.json').write_text(json.dumps(commands, indent=1))
        sim = subprocess.Popen(sim_cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
        procs.append(('sim', sim))
        for line in sim.stdout:
            sys.stderr.write(line)
            sys.stderr.flush()
            if line.strip() == 'fault: leader_crash':        # the scenario's fault: the leader process dies
                for name, p in procs:
                    if name == 'leader' and p.poll() is None:
                        os.killpg(p.pid, signal.SIGKILL)
                        print('run_scenario: leader process killed (leader_crash fault)', file=sys.stderr)
            if time.monotonic() - wall0 > args.timeout:
                print('run_scenario: wall-clock limit reached', file=sys.stderr)
                break
            for name, p in procs:
                if name != 'sim' and p.poll() is not None and p.returncode not in (0, -2, -9):
                    print(f'run_scenario: {name} exited with {p.returncode} (see {args.out}/{name}.log)',
                          file=sys.stderr)
        rc = sim.wait()
    except KeyboardInterrupt:
        print('run_scenario: interrupted, stopping every process', file=sys.stderr)
        rc = 130
    finally:
        stop_all()
        for f in logs.values():
            f.close()
    metrics_path = args.out / 'metrics.json'
    if not metrics_path.exists():
        print(f'run_scenario: the sim wrote no metrics (exit {rc}); logs in {args.out}', file=sys.stderr)
        return rc or 1
    try:
        from plots import run_figures

        for name, status in run_figures(args.out, scenario, snapshots=not args.no_snapshots).items():
            if status != 'ok':
                print(f'run_scenario: {name} not written: {status}', file=sys.stderr)
    except Exception as exc:  # a figure must not hide the metrics
        print(f'run_scenario: figures not written: {exc}', file=sys.stderr)
    metrics = json.loads(metrics_path.read_text())
    keys = ('completed', 'end_reason', 'fallen', 'grasp_kept', 'realtime_factor', 'object_path_rmse_m',
            'follower_velocity_rmse_mps')
    print(json.dumps({k: metrics.get(k) for k in keys}, indent=1))
    return rc


def record_available() -> bool:
    return pathlib.Path(executable('coop_sim', 'record_node')).exists()


def write_follower_params(scenario, path: pathlib.Path) -> None:
    """The follower's own parameter file: its admittance overrides and the obstacles on its side only."""
    import yaml

    from coop_control.admittance import FOLLOWER_ADMITTANCE

    data = {}
    if scenario.follower_admittance != FOLLOWER_ADMITTANCE:
        data['admittance'] = scenario.follower_admittance.to_dict()
    obstacles = scenario.planner_map('follower')
    if obstacles:
        data['obstacles'] = obstacles
    path.write_text(yaml.safe_dump(data))


def write_leader_params(scenario, path: pathlib.Path) -> None:
    """The leader's own parameter file: the scenario's task, the world's stance distance, its own map."""
    from coop_control.robot_model import load_robot
    from coop_sim.coop_world import stance_distance_m

    scenario.leader_params(stance_distance_m(load_robot('g1'))).to_yaml(path)


if __name__ == '__main__':
    sys.exit(main())
