"""Largest lateral torso push (N over 0.2 s) the follower survives while carrying, per IS-MPC mode.

Usage: scripts/push_sweep.sh [--scenario h1] [--modes reference observer] [--t 4.0] [--after 4.0] [--json FILE]

Each trial is the scenario in one process with a ``push`` fault on the follower's torso at ``--t``
(world +y, 0.2 s) and runs ``--after`` seconds more; the follower's agent uses ``mpc_state`` = the
mode (``reference``: open loop with the known-load feed-forward, the default; ``observer``: the robust
IS-MPC of [13], closed on the disturbance observer). Bisection to 2 N between 0 and ``--max``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys


def survives(scenario_name: str, mode: str, force_n: float, t_s: float, after_s: float) -> bool:
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import load_scenario

    base = load_scenario(scenario_name)
    from coop_sim.scenario import FaultSpec

    push = FaultSpec('push', t_s, 'follower', 0.2, (0.0, float(force_n), 0.0))
    scenario = dataclasses.replace(base, faults=(push,), duration_s=t_s + after_s)

    def configure(roles):
        agent = roles['follower'].agent
        agent.p = dataclasses.replace(agent.p, mpc_state=mode)

    m = run_inprocess(scenario, configure=configure)
    return bool(m['completed']) and not m['hands_opened_s']      # still up, and still carrying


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
    from coop_sim.scenario import ScenarioError, load_scenario

    try:
        load_scenario(args.scenario)
    except ScenarioError as exc:
        print(f'push_sweep: {exc}', file=sys.stderr)
        return 2
    results = {}
    for mode in args.modes:
        lo, hi = 0.0, args.max
        if survives(args.scenario, mode, hi, args.t, args.after):
            results[mode] = hi
            print(f'{mode}: survives the largest push tried, {hi:.0f} N', flush=True)
            continue
        while hi - lo > 2.0:
            mid = 0.5 * (lo + hi)
            ok = survives(args.scenario, mode, mid, args.t, args.after)
            print(f'  {mode}: {mid:6.1f} N -> {"survived" if ok else "fell"}', file=sys.stderr, flush=True)
            lo, hi = (mid, hi) if ok else (lo, mid)
        results[mode] = lo
        print(f'{mode}: largest lateral push survived {lo:.0f} N over 0.2 s ({lo * 0.2:.1f} N s)', flush=True)
    if args.json:
        with open(args.json, 'w') as fh:
            json.dump({'scenario': args.scenario, 'push_time_s': args.t, 'largest_push_n': results}, fh, indent=2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
