"""Monte Carlo evaluation: random scenarios within the envelope, each run in lockstep, and a summary.

Usage: scripts/monte_carlo.sh --runs N --out DIR [--seed S] [--ros] [--duration S] [--carriers 3,4]
                              [--mpc-state observer] [--leader-feel] [--workers N | --scheduler ADDRESS]
       scripts/monte_carlo.sh --resume DIR [--workers N | --scheduler ADDRESS]

The scenarios are drawn first, in order, from the seed (DIR/batch.json, DIR/run_NNN/scenario.yaml), so the
results do not depend on how the runs are spread. Each run writes DIR/run_NNN/result.json (its metrics) when it
finishes; DIR/summary.json (runs, successes, failures, distributions of the path and velocity errors) and
DIR/summary.md (a table) are rebuilt from those at the end. --workers N runs N processes on this machine
(default: the cores); --scheduler ADDRESS sends the runs to a running Dask distributed cluster (optional
extra: pip install -r requirements-cluster.txt; its workers must run this workspace's environment, e.g.
`source scripts/env.sh; dask worker ADDRESS --nthreads 1`). --resume DIR runs only the runs of DIR that have
no result.json (an interrupted batch, a killed worker) and rebuilds the summary. Runs use the one-process
lockstep runner (same world, roles and metrics as the nodes; no DDS); --ros runs each through
scripts/run_scenario.sh instead (three processes, slower).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

SCRIPTS = pathlib.Path(__file__).resolve().parent


def build_parser() -> argparse.ArgumentParser:
    from coop_control.agent import add_mpc_state_argument

    p = argparse.ArgumentParser(prog='monte_carlo.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('--runs', type=int, default=None, help='number of random scenarios')
    p.add_argument('--out', type=pathlib.Path, default=None, help='output directory')
    p.add_argument('--resume', type=pathlib.Path, default=None, metavar='DIR',
                   help='continue the batch in DIR: only its runs without result.json, then the summary')
    p.add_argument('--workers', type=int, default=None,
                   help='parallel processes on this machine (default: the cores this process may use)')
    p.add_argument('--scheduler', default=None, metavar='ADDRESS',
                   help='a Dask distributed scheduler (tcp://host:8786) to run the batch on (optional extra)')
    p.add_argument('--seed', type=int, default=0, help='seed of the scenario generator (default 0)')
    p.add_argument('--ros', action='store_true', help='run each scenario with three ROS processes')
    p.add_argument('--duration', type=float, default=None, help='cut every run to this many seconds')
    p.add_argument('--mass', type=float, nargs=2, default=(5.0, 15.0), metavar=('MIN', 'MAX'),
                   help="object mass range, kg (default 5 15: the issue's envelope), for two carriers; scaled with "
                        'more so that the most loaded carrier bears as much')
    add_mpc_state_argument(p)
    p.add_argument('--leader-feel', action='store_true',
                   help="every robot leader feels its followers (the scenario's leader.feel.enabled; an extension "
                        'beyond the paper, off by default)')
    p.add_argument('--carriers', default='2', help='carriers per run, a comma-separated list cycled over the runs '
                                                  '(2, 3, 4; default 2)')
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error(f'--workers must be at least 1, got {args.workers}')
    if args.workers is not None and args.scheduler is not None:
        parser.error('--workers and --scheduler exclude each other (the cluster has its own workers)')
    if args.scheduler is not None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            parser.error('--scheduler needs the optional cluster extra: pip install -r requirements-cluster.txt')
    from coop_sim.montecarlo import BatchInterrupted, default_workers

    workers = args.workers or default_workers()
    if args.resume is not None:
        if args.runs is not None or args.out is not None or args.mpc_state is not None or args.leader_feel:
            parser.error('--resume DIR takes the batch from DIR/batch.json: no --runs, --out, --mpc-state or '
                         '--leader-feel')
        from coop_sim.montecarlo import load_batch, resume_monte_carlo

        try:
            batch = load_batch(args.resume)
        except FileNotFoundError as exc:
            parser.error(f'--resume: {exc}')
        try:
            summary = resume_monte_carlo(args.resume, workers, args.scheduler,
                                         SCRIPTS / 'run_scenario.py' if batch['mode'] == 'ros' else None)
        except BatchInterrupted as exc:
            print(f'monte_carlo: {exc}', file=sys.stderr)
            return 1
        print(f'monte_carlo: {summary["successes"]}/{summary["runs"]} succeeded; {args.resume / "summary.md"}')
        return 0
    if args.runs is None or args.out is None:
        parser.error('--runs and --out are required (or --resume DIR)')
    if args.runs < 1:
        parser.error(f'--runs must be at least 1, got {args.runs}')
    if args.duration is not None and not args.duration > 0:
        parser.error('--duration must be positive')
    if not 0 < args.mass[0] <= args.mass[1]:
        parser.error(f'--mass needs 0 < MIN <= MAX, got {args.mass}')
    try:
        carriers = tuple(int(c) for c in args.carriers.split(','))
    except ValueError:
        parser.error(f'--carriers: expected a comma-separated list of 2, 3 or 4, got {args.carriers!r}')
    if not carriers or any(c not in (2, 3, 4) for c in carriers):
        parser.error(f'--carriers: expected a comma-separated list of 2, 3 or 4, got {args.carriers!r}')
    from coop_sim.montecarlo import Envelope, run_monte_carlo

    try:
        summary = run_monte_carlo(args.out, args.runs, args.seed, Envelope(mass_kg=tuple(args.mass)), args.duration,
                                  SCRIPTS / 'run_scenario.py' if args.ros else None, carriers, workers,
                                  args.scheduler, args.mpc_state, args.leader_feel)
    except BatchInterrupted as exc:
        print(f'monte_carlo: {exc}', file=sys.stderr)
        return 1
    print(f'monte_carlo: {summary["successes"]}/{summary["runs"]} succeeded; {args.out / "summary.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
