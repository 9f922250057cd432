"""The heaviest object a scenario's carry survives (1 kg steps), per IS-MPC mode, and which joint limit ends it.

Usage: scripts/heaviest_table.sh [--scenario s1] [--modes reference observer] [--start 10] [--step 1] [--max 60]
                                 [--duration S] [--json FILE]

Each trial runs the scenario in one process with the object's mass replaced and every robot's mpc_state set to
the mode; the mass rises by --step from --start until a trial fails (a fall, a lost grasp or a hand letting go).
The joint that ends it is the one most often at its effort (or position) limit in the second before the last
half second (the fall itself) of the failed run.
"""

from __future__ import annotations

import argparse
import sys

from coop_control.agent import MPC_STATES


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='heaviest_table.sh', description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split('\n\n', 2)[2])
    p.add_argument('--scenario', default='s1')
    p.add_argument('--modes', nargs='+', default=['reference', 'observer'], choices=MPC_STATES)
    p.add_argument('--start', type=float, default=None, help="first mass, kg (default: the scenario's object)")
    p.add_argument('--step', type=float, default=1.0, help='mass step, kg (default 1)')
    p.add_argument('--max', type=float, default=60.0, help='heaviest mass tried, kg (default 60)')
    p.add_argument('--duration', type=float, default=None, help="seconds per trial (default: the scenario's)")
    p.add_argument('--json', default=None, help='write the results to this file')
    args = p.parse_args(argv)
    if args.step <= 0 or args.max <= 0 or (args.start is not None and args.start <= 0) \
            or (args.duration is not None and args.duration <= 0):
        p.error('--start, --step, --max and --duration must be positive')
    from coop_sim.heaviest_table import heaviest_table
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        p.error(str(exc))
    start = scenario.object.mass_kg if args.start is None else args.start
    heaviest_table(args.scenario, args.modes, start, args.step, args.max, args.duration, args.json)
    return 0


if __name__ == '__main__':
    sys.exit(main())
