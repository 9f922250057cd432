"""The time-varying LIP from the measured vertical hand force against the paper's nominal one, side by side.

Usage: scripts/tv_lip_compare.sh [--cases mass_up mass_down s4 human_load] [--duration S] [--json FILE]
                                 [--no-grasp-guard]

Each case runs in one process twice, every robot with lip_force = nominal (the paper's eta from the weighed load),
then measured (eta_k along the MPC horizon from the filtered wrist forces, and the lift's known change). Cases:
mass_up / mass_down (a carry at 0.05 m/s, the table 10 -> 16 / 4 kg at t = 8 s), s4 (the lift), human_load (a human
leader lets half of its share of the weight go at t = 8 s). Per robot: ZMP margin to the support polygon's edge
(minimum, 1st percentile), CoM tracking error (RMS, max), falls, grasp, the largest hand-force deviation and roll the
grasp guard judges, tick time (p50). --no-grasp-guard (a diagnosis) keeps every hand closed. Prints a table;
--json writes {case: {nominal: ..., measured: ...}} (coop_sim.tv_lip_compare).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

from coop_sim.tv_lip_compare import CASES


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='tv_lip_compare.sh', description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split('\n\n', 2)[2])
    p.add_argument('--cases', nargs='+', default=list(CASES), choices=CASES, help='cases to run (default all)')
    p.add_argument('--duration', type=float, default=None, help='override every case duration (s)')
    p.add_argument('--json', type=pathlib.Path, default=None, help='write the results to this file')
    p.add_argument('--no-grasp-guard', action='store_true', help='the grasp guards never let go (a diagnosis)')
    args = p.parse_args(argv)
    if args.duration is not None and not args.duration > 0:
        p.error('--duration must be positive')
    from coop_sim.tv_lip_compare import compare, table

    results = compare(args.cases, args.duration, args.json, lambda line: print(line, file=sys.stderr, flush=True),
                      not args.no_grasp_guard)
    print(table(results))
    return 0


if __name__ == '__main__':
    sys.exit(main())
