"""Monte Carlo evaluation: random scenarios within the envelope, each run in lockstep, and a summary.

Usage: scripts/monte_carlo.sh --runs N --out DIR [--seed S] [--ros] [--duration S] [--carriers 3,4]

Each run's scenario and metrics go to DIR/run_NNN/; DIR/summary.json (runs, successes, failures,
distributions of the path and velocity errors) and DIR/summary.md (a table). Runs use the
one-process lockstep runner (same world, roles and metrics as the nodes; no DDS); ``--ros`` runs
each through scripts/run_scenario.sh instead (three processes, slower).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

SCRIPTS = pathlib.Path(__file__).resolve().parent


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='monte_carlo.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('--runs', type=int, required=True, help='number of random scenarios')
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    p.add_argument('--seed', type=int, default=0, help='seed of the scenario generator (default 0)')
    p.add_argument('--ros', action='store_true', help='run each scenario with three ROS processes')
    p.add_argument('--duration', type=float, default=None, help='cut every run to this many seconds')
    p.add_argument('--mass', type=float, nargs=2, default=(5.0, 15.0), metavar=('MIN', 'MAX'),
                   help="object mass range, kg (default 5 15: the issue's envelope), for two carriers; scaled with "
                        'more so that the most loaded carrier bears as much')
    p.add_argument('--carriers', default='2', help='carriers per run, a comma-separated list cycled over the runs '
                                                  '(2, 3, 4; default 2)')
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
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

    summary = run_monte_carlo(args.out, args.runs, args.seed, Envelope(mass_kg=tuple(args.mass)), args.duration,
                              SCRIPTS / 'run_scenario.py' if args.ros else None, carriers)
    print(f'monte_carlo: {summary["successes"]}/{summary["runs"]} succeeded; {args.out / "summary.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
