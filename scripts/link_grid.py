"""A scenario over a grid of one agent's link impairments: one-way latency x loss (link_grid.json, link_grid.md).

Usage: scripts/link_grid.sh [--scenario s1] [--agent follower] [--latency 0,2,5,10] [--loss 0,1,5]
                            [--jitter-fraction 0.2] [--duration S] [--ros] --out DIR

Each point impairs AGENT's link both ways for the whole run (coop_sim.network: on the sim clock, so the
one-process run here and the ROS run see the same link); DIR/lat<L>_loss<P>/ holds its metrics.json. The table:
completed or not, the follower velocity RMSE, the peak follower hand force and the link's counters. s1 is 30 s
of sim time: about 15-25 s of CPU per point in one process, 12 points by default.
"""

from __future__ import annotations

import argparse
import pathlib
import sys


def number_list(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(',')]
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a comma-separated list of numbers, got {text!r}') from None
    if not values or any(v < 0 for v in values):
        raise argparse.ArgumentTypeError(f'expected non-negative numbers, got {text!r}')
    return values


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='link_grid.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('--scenario', default='s1', help='bundled scenario name or YAML path (default s1)')
    p.add_argument('--agent', default='follower', help='whose link is impaired (default follower)')
    p.add_argument('--latency', type=number_list, default=[0, 2, 5, 10], help='one-way latencies, ms (0,2,5,10)')
    p.add_argument('--loss', type=number_list, default=[0, 1, 5], help='loss percentages (0,1,5)')
    p.add_argument('--jitter-fraction', type=float, default=0.2,
                   help='jitter (uniform +-) as a fraction of the latency, 0..1 (default 0.2)')
    p.add_argument('--duration', type=float, default=None, help='cut every run to this many seconds')
    p.add_argument('--ros', action='store_true', help='run each point as separate ROS processes (run_scenario.sh)')
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    args = p.parse_args(argv)
    if not 0 <= args.jitter_fraction <= 1:
        p.error(f'--jitter-fraction must be in 0..1, got {args.jitter_fraction}')
    if any(v > 100 for v in args.loss):
        p.error(f'--loss: percentages are at most 100, got {args.loss}')
    if args.duration is not None and not args.duration > 0:
        p.error('--duration must be positive')
    from coop_sim.link_sweep import run_link_grid
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
        if args.agent not in scenario.robot_names:
            p.error(f'--agent: expected one of {", ".join(scenario.robot_names)}, got {args.agent!r}')
    except ScenarioError as exc:
        print(f'link_grid: {exc}', file=sys.stderr)
        return 2
    runner = pathlib.Path(__file__).resolve().parent / 'run_scenario.py' if args.ros else None
    run_link_grid(args.scenario, args.out, args.agent, args.latency, args.loss, args.jitter_fraction, args.duration,
                  runner)
    print((args.out / 'link_grid.md').read_text())
    return 0


if __name__ == '__main__':
    sys.exit(main())
