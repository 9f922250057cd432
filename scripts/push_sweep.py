"""Largest lateral torso push (N over 0.2 s) the follower survives while carrying, per IS-MPC mode.

Usage: scripts/push_sweep.sh [--scenario h1] [--modes reference observer] [--t 4.0] [--after 4.0] [--json FILE]

Each trial is the scenario in one process with a ``push`` fault on the follower's torso at ``--t``
(world +y, 0.2 s) and runs ``--after`` seconds more; the follower's agent uses ``mpc_state`` = the
mode (``reference``: open loop with the known-load feed-forward, the default; ``observer``: the robust
IS-MPC of [13], closed on the disturbance observer). Bisection to 2 N between 0 and ``--max``.
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='push_sweep.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('--scenario', default='h1', help='scenario (default h1: the human leader, the follower alone)')
    p.add_argument('--modes', nargs='+', default=['reference', 'observer'], choices=['reference', 'observer',
                                                                                      'measured', 'blend'])
    p.add_argument('--t', type=float, default=4.0, help='push time, s (default 4)')
    p.add_argument('--after', type=float, default=4.0, help='seconds simulated after the push (default 4)')
    p.add_argument('--max', type=float, default=160.0, help='largest push tried, N (default 160)')
    p.add_argument('--json', default=None, help='write the results to this file')
    args = p.parse_args(argv)
    if not (args.t > 0 and args.after > 0 and args.max > 0):
        p.error('--t, --after and --max must be positive')
    from coop_sim.push_sweep import push_sweep
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'push_sweep: {exc}', file=sys.stderr)
        return 2
    push_sweep(args.scenario, args.modes, args.t, args.after, args.max, args.json)
    return 0


if __name__ == '__main__':
    sys.exit(main())
