"""Run a scenario headless: sim, leader and follower as separate processes, then metrics and plots.

Usage: scripts/run_scenario.sh SCENARIO --out DIR [--duration S] [--no-record] [--realtime | --free-run] [--video]
                              [--live [--live-port P] [--live-host H]] [--hosts] [--link AGENT:LAT_MS:JIT_MS:LOSS_PCT]

SCENARIO is a bundled name (s1, ...) or a YAML path. The processes get a ROS domain of their own
and discovery limited to this machine; all of them are stopped on exit or Ctrl-C (no orphans).
Writes DIR/metrics.json, DIR/timeseries.npz, DIR/run.mcap (through record_node, when available),
DIR/velocity.png, DIR/footsteps.png, DIR/snapshots.png (coop_sim.plots) and DIR/processes.json (the
command line of every process started); with --video also DIR/run.mp4 (coop_sim.video), rendered after
the run from what the sim saved. run.mcap carries /scene, the 3D view Foxglove shows with
docs/foxglove_layout.json. --live serves the same topics and scene while the run goes (Foxglove WebSocket
protocol, on this machine, port 8765 by default); the run itself is the same with or without it. --hosts puts
every process on a host of its own (network namespaces on one bridge; DDS over UDP, no shared memory); --link
impairs an agent's network link (latency, jitter, loss; coop_sim.network), as link faults in the scenario do.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import signal
import sys

from coop_control.agent import add_mpc_state_argument
from coop_sim.live_view import DEFAULT_HOST, DEFAULT_PORT
from coop_sim.network import add_link_argument
from coop_sim.video import add_video_arguments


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
    p.add_argument('--hosts', action='store_true',
                   help='each process on a host of its own: a network namespace per process, veth links to one '
                        'bridge, a private subnet for the run, DDS over UDP on it with no shared memory '
                        '(coop_sim.hosts; needs root); DIR/hosts.json names them and the bytes each one sent')
    add_link_argument(p)
    add_mpc_state_argument(p)
    add_video_arguments(p)
    p.add_argument('--live', action='store_true',
                   help='serve the 3D scene and every topic live over the Foxglove WebSocket protocol (the recorder '
                        'serves it: not with --no-record)')
    p.add_argument('--live-port', type=int, default=DEFAULT_PORT,
                   help='port of the live view (default %(default)s; 0: any free port, named in DIR/record.log)')
    p.add_argument('--live-host', default=DEFAULT_HOST,
                   help='address the live view listens on (default %(default)s: this machine only)')
    return p


def live_port_problem(host: str, port: int) -> str | None:
    """Why the live view could not listen on ``host:port`` (the port in use, a bad address); None if it can."""
    import socket

    try:
        with socket.socket() as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)     # as the server binds (TIME_WAIT is fine)
            probe.bind((host, port))
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from coop_sim.launcher import LaunchOptions, launch_scenario
    from coop_sim.network import LinkOption, scenario_with_links
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
        links = [LinkOption.parse(t) for t in args.link]
        if links:
            args.out.mkdir(parents=True, exist_ok=True)
            scenario = scenario_with_links(scenario, links, args.out / 'scenario.yaml')
    except (ScenarioError, ValueError) as exc:
        print(f'run_scenario: {exc}', file=sys.stderr)
        return 2
    if args.realtime and args.free_run:
        print('run_scenario: --realtime and --free-run exclude each other', file=sys.stderr)
        return 2
    if args.duration is not None and not args.duration > 0:
        print('run_scenario: --duration must be positive', file=sys.stderr)
        return 2
    if args.live and args.no_record:
        print('run_scenario: --live is served by the recorder; it cannot go with --no-record', file=sys.stderr)
        return 2
    if args.hosts and args.live:
        print('run_scenario: --live serves on this machine; with --hosts the recorder is on a host of its own',
              file=sys.stderr)
        return 2
    if args.hosts:
        from coop_sim.hosts import hosts_problem

        if (problem := hosts_problem()) is not None:
            print(f'run_scenario: {problem}', file=sys.stderr)
            return 2
    if not 0 <= args.live_port <= 65535:
        print(f'run_scenario: --live-port must be in 0..65535, got {args.live_port}', file=sys.stderr)
        return 2
    if args.live and (busy := live_port_problem(args.live_host, args.live_port)):
        print(f'run_scenario: --live: cannot listen on {args.live_host}:{args.live_port}: {busy}', file=sys.stderr)
        return 2
    if args.live:
        where = (f'ws://{args.live_host}:{args.live_port}' if args.live_port
                 else f'the port named in {args.out}/record.log')
        print(f'run_scenario: live view on {where} (Foxglove: Open connection, Foxglove WebSocket; layout '
              'docs/foxglove_layout.json)', file=sys.stderr)
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    options = LaunchOptions(duration_s=args.duration, realtime=args.realtime, free_run=args.free_run,
                            record=not args.no_record, domain_id=args.domain_id,
                            follower_params=args.follower_params, timeout_s=args.timeout, task_topic=args.task_topic,
                            live_port=args.live_port if args.live else None, live_host=args.live_host,
                            hosts=args.hosts, mpc_state=args.mpc_state)
    rc = launch_scenario(scenario, args.out, options)
    metrics_path = args.out / 'metrics.json'
    if not metrics_path.exists():
        print(f'run_scenario: the sim wrote no metrics (exit {rc}); logs in {args.out}', file=sys.stderr)
        return rc or 1
    try:
        from coop_sim.plots import run_figures

        for name, status in run_figures(args.out, scenario, snapshots=not args.no_snapshots).items():
            if status != 'ok':
                print(f'run_scenario: {name} not written: {status}', file=sys.stderr)
    except Exception as exc:  # a figure must not hide the metrics
        print(f'run_scenario: figures not written: {exc}', file=sys.stderr)
    if args.video:
        from coop_sim.video import write_run_video

        write_run_video(args.out, scenario, args.video_size, 'run_scenario')
    metrics = json.loads(metrics_path.read_text())
    keys = ('completed', 'end_reason', 'fallen', 'grasp_kept', 'realtime_factor', 'object_path_rmse_m',
            'follower_velocity_rmse_mps')
    summary = {k: metrics.get(k) for k in keys}
    if 'network' in metrics:
        summary['network'] = metrics['network']
    print(json.dumps(summary, indent=1))
    return rc


if __name__ == '__main__':
    sys.exit(main())
