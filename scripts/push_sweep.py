"""Largest lateral torso push (N, over 0.2 s or longer) a robot survives, carrying and walking alone, per IS-MPC mode.

Usage: scripts/push_sweep.sh [--scenario h1] [--agent follower|leader] [--modes reference observer] [--t 4.0]
                             [--after 4.0] [--max 160] [--push-duration 0.2] [--no-walking] [--json FILE]

Carrying: the scenario in one process with a push fault on --agent's torso at --t (for --push-duration s, 0.2 by
default, towards +y and towards -y), --after seconds more; survived = up and still holding. Walking alone: one
G1 walking forward, pushed at 4 s. Every robot runs mpc_state = the mode (reference: open loop with the
known-load feed-forward; observer: the robust IS-MPC of [13] closed on the disturbance observer). A push counts
when survived in both directions; bisection to 2 N between 0 and --max. Prints the modes side by side with their
ratio to the first; --json writes {mode: {carrying_n, walking_n, carrying_by_direction_n,
walking_by_direction_n}}.
"""

from __future__ import annotations

import argparse
import sys

from coop_control.agent import MPC_STATES
from coop_sim.push_sweep import PUSH_DURATION_S


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='push_sweep.sh', description=__doc__.split('\n\n')[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split('\n\n', 2)[2])
    p.add_argument('--scenario', default='h1', help='scenario (default h1: the human leader, the follower alone)')
    p.add_argument('--agent', default='follower', choices=['follower', 'leader'], help='the robot pushed')
    p.add_argument('--modes', nargs='+', default=['reference', 'observer'], choices=MPC_STATES)
    p.add_argument('--t', type=float, default=4.0, help='push time, s (default 4)')
    p.add_argument('--after', type=float, default=4.0, help='seconds simulated after the push (default 4)')
    p.add_argument('--max', type=float, default=160.0, help='largest push tried, N (default 160)')
    p.add_argument('--push-duration', type=float, default=PUSH_DURATION_S,
                   help=f'how long each push lasts, s (default {PUSH_DURATION_S}; longer: a sustained push)')
    p.add_argument('--no-walking', action='store_true', help='skip the walking-alone sweep')
    p.add_argument('--json', default=None, help='write the results to this file')
    args = p.parse_args(argv)
    if not (args.t > 0 and args.after > 0 and args.max > 0 and args.push_duration > 0):
        p.error('--t, --after, --max and --push-duration must be positive')
    from coop_sim.push_sweep import push_sweep
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        scenario = load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'push_sweep: {exc}', file=sys.stderr)
        return 2
    if args.agent == 'leader' and scenario.leader.kind != 'robot':
        print(f'push_sweep: scenario {args.scenario} has no robot leader to push', file=sys.stderr)
        return 2
    push_sweep(args.scenario, args.modes, args.t, args.after, args.max, args.agent, not args.no_walking, args.json,
               args.push_duration)
    return 0


if __name__ == '__main__':
    sys.exit(main())
