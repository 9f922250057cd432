"""Largest lateral torso push (N over 0.2 s) the follower survives while carrying, per IS-MPC mode.

Each trial is the scenario in one process with a ``push`` fault on the follower's torso at ``t_s``
(world +y, 0.2 s) and runs ``after_s`` seconds more; the follower's agent uses ``mpc_state`` = the
mode (``reference``: open loop with the known-load feed-forward, the default; ``observer``: the robust
IS-MPC of [13], closed on the disturbance observer). :func:`largest_push` bisects to 2 N between 0 and
the largest push tried.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
from collections.abc import Sequence

PUSH_DURATION_S = 0.2
RESOLUTION_N = 2.0


def survives(scenario_name: str, mode: str, force_n: float, t_s: float, after_s: float) -> bool:
    """Whether the follower, IS-MPC in ``mode``, is still up and still carrying after the push."""
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import FaultSpec, load_scenario

    base = load_scenario(scenario_name)
    push = FaultSpec('push', t_s, 'follower', PUSH_DURATION_S, (0.0, float(force_n), 0.0))
    scenario = dataclasses.replace(base, faults=(push,), duration_s=t_s + after_s)

    def configure(roles):
        agent = roles['follower'].agent
        agent.p = dataclasses.replace(agent.p, mpc_state=mode)

    m = run_inprocess(scenario, configure=configure)
    return bool(m['completed']) and not m['hands_opened_s']


def largest_push(scenario_name: str, mode: str, t_s: float, after_s: float, max_n: float) -> float:
    """The largest push survived in ``mode`` (``max_n`` when that one is), printing each trial."""
    lo, hi = 0.0, max_n
    if survives(scenario_name, mode, hi, t_s, after_s):
        print(f'{mode}: survives the largest push tried, {hi:.0f} N', flush=True)
        return hi
    while hi - lo > RESOLUTION_N:
        mid = 0.5 * (lo + hi)
        ok = survives(scenario_name, mode, mid, t_s, after_s)
        print(f'  {mode}: {mid:6.1f} N -> {"survived" if ok else "fell"}', file=sys.stderr, flush=True)
        lo, hi = (mid, hi) if ok else (lo, mid)
    print(f'{mode}: largest lateral push survived {lo:.0f} N over {PUSH_DURATION_S} s '
          f'({lo * PUSH_DURATION_S:.1f} N s)', flush=True)
    return lo


def push_sweep(scenario_name: str, modes: Sequence[str], t_s: float, after_s: float, max_n: float,
               json_path: pathlib.Path | str | None = None) -> dict[str, float]:
    """{mode: largest push survived, N}; written to ``json_path`` when given."""
    results = {mode: largest_push(scenario_name, mode, t_s, after_s, max_n) for mode in modes}
    if json_path:
        with open(json_path, 'w') as fh:
            json.dump({'scenario': scenario_name, 'push_time_s': t_s, 'largest_push_n': results}, fh, indent=2)
    return results
