"""Run every bundled scenario (s1..s4, h1, ...) and write a report table with the figures linked.

Usage: scripts/run_all_scenarios.sh --out DIR [--inprocess] [--only s2,s4] [--no-snapshots] [--video]

Each scenario runs in DIR/<name>/ through scripts/run_scenario.py (sim, leader and follower as three
processes; the real thing) or, with --inprocess, scripts/run_inprocess.py (one process, no ROS), one
after the other. DIR/report.md gets one row per scenario: completed / end reason, falls, grasp kept,
object path RMSE, follower velocity RMSE, footprint-obstacle and object-obstacle clearance, real-time
factor, wall time, and links to velocity.png, footsteps.png, snapshots.png and, with --video, each run's
run.mp4 (rendered after its run, about 1-2 min per 30 s of sim time). DIR/summary.json holds the same
numbers. Exit status 0 when every scenario completed.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

SCRIPTS = pathlib.Path(__file__).resolve().parent


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='run_all_scenarios.sh', description=__doc__.split('\n\n')[0],
                                epilog='\n\n'.join(__doc__.split('\n\n')[1:]),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory (one folder per scenario)')
    p.add_argument('--inprocess', action='store_true', help='one process per scenario, no ROS (faster)')
    p.add_argument('--only', default='', help='comma-separated scenario names (default: every bundled one)')
    p.add_argument('--no-snapshots', action='store_true', help='skip the offscreen renders')
    p.add_argument('--video', action='store_true', help="also render each run's run.mp4 and link it in the report")
    p.add_argument('--timeout', type=float, default=1800.0, help='wall-clock limit per scenario (s)')
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    from coop_sim.scenario import bundled_scenarios
    from coop_sim.scenario_report import run_all

    names = [n for n in args.only.split(',') if n] or bundled_scenarios()
    unknown = sorted(set(names) - set(bundled_scenarios()))
    if unknown:
        print(f'run_all_scenarios: unknown scenario(s) {", ".join(unknown)} (bundled: '
              f'{", ".join(bundled_scenarios())})', file=sys.stderr)
        return 2
    runner = SCRIPTS / ('run_inprocess.py' if args.inprocess else 'run_scenario.py')
    mode = 'in process' if args.inprocess else 'three processes (run_scenario)'
    rows = run_all(names, args.out, runner, mode, snapshots=not args.no_snapshots, timeout_s=args.timeout,
                   video=args.video)
    print(f'run_all_scenarios: {args.out / "report.md"}', file=sys.stderr)
    return 0 if all(r['completed'] for r in rows) else 1


if __name__ == '__main__':
    sys.exit(main())
