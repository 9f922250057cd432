"""The leader pacing its task by what it feels of its follower (feel on) against the paper's leader (off).

Usage: scripts/leader_feel_compare.sh [--cases blocked crash lag s1 s2 s3 s4] [--out DIR]
       scripts/leader_feel_compare.sh --summarise [--cases ...] [--out DIR]
       scripts/leader_feel_compare.sh --record-profiles tests/data/follower_feel_profiles.npz [--traces DIR]

Each case runs in one process with the leader's feel on, then off (coop_sim.leader_feel_compare): blocked (s1, the
follower's way blocked at 4 s for 3 s), crash (s1, the follower's process stops at 4 s), lag (s1 with a follower
whose hands are ten times as damped), and the normal s1 .. s4 (n3: n3_long_table, two followers, on request).
Writes DIR/leader_feel.json (a row per run: peak leader hand force, falls, grasp kept, path error after the fault,
recovery time after a block, path RMSE, follower velocity RMSE), DIR/leader_feel.md (the table) and each run's
trace (DIR/<case>_<on|off>.npz); prints the table.
--summarise rebuilds the rows and the table from the traces in DIR (no runs). --record-profiles FILE instead records
the force profiles the unit tests of coop_control.follower_feel replay (from the traces a comparison saved in
--traces DIR, else from runs made for it).
"""

from __future__ import annotations

import argparse
import pathlib
import sys


def main(argv=None) -> int:
    from coop_sim.leader_feel_compare import (
        CASES,
        DEFAULT_CASES,
        compare,
        record_profiles,
        summarise_traces,
        table,
        write_tables,
    )

    p = argparse.ArgumentParser(prog='leader_feel_compare.sh', description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split('\n\n', 2)[2])
    p.add_argument('--cases', nargs='+', default=list(DEFAULT_CASES), choices=list(CASES),
                   help=f'default: {" ".join(DEFAULT_CASES)}')
    p.add_argument('--out', type=pathlib.Path, default=pathlib.Path('runs/leader_feel'),
                   help='output directory (default runs/leader_feel)')
    p.add_argument('--record-profiles', type=pathlib.Path, default=None, metavar='FILE',
                   help='record the unit tests\' force profiles into FILE (.npz) instead')
    p.add_argument('--summarise', action='store_true', help='rebuild the table from the traces in --out, no runs')
    p.add_argument('--traces', type=pathlib.Path, default=None, metavar='DIR',
                   help='with --record-profiles: take the runs from the traces a comparison saved in DIR')
    args = p.parse_args(argv)
    log = lambda line: print(line, file=sys.stderr, flush=True)   # noqa: E731
    if args.record_profiles is not None:
        record_profiles(args.record_profiles, args.traces, log)
        return 0
    if args.summarise:
        missing = [c for c in args.cases if not (args.out / f'{c}_on.npz').exists()
                   or not (args.out / f'{c}_off.npz').exists()]
        if missing:
            print(f'leader_feel_compare: no traces of {", ".join(missing)} in {args.out}', file=sys.stderr)
            return 2
        rows = summarise_traces(args.cases, args.out)
        write_tables(rows, args.out)
    else:
        rows = compare(args.cases, args.out, log=log)
    print(table(rows))
    return 0


if __name__ == '__main__':
    sys.exit(main())
