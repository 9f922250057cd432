"""Largest lateral torso push (N, over 0.2 s or longer) a robot survives, carrying and walking alone, per IS-MPC mode.

Carrying: each trial is the scenario in one process with a ``push`` fault on the torso of ``agent`` (the
leader or the follower) at ``t_s`` (world +y or -y, for ``push_duration_s``: 0.2 s by default, a sustained push
when longer), run ``after_s`` seconds more; survived = the
run completes (nobody fell, the grasp kept) and no hand let go. Walking alone: one G1 walking forward
(:mod:`coop_sim.walk_bench`) pushed at ``walk_push_t_s``; survived = it did not fall. Every robot's
agent uses ``mpc_state`` = the mode (``reference``: open loop with the known-load feed-forward;
``observer``: the robust IS-MPC of [13], closed on the disturbance observer, with the WBC weights it needs,
``coop_control.agent.wbc_params_for``). A push is survived in a
mode when it is survived towards +y and towards -y; :func:`largest_push` bisects to ``RESOLUTION_N``
between 0 and the largest push tried.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
from collections.abc import Callable, Sequence

PUSH_DURATION_S = 0.2
RESOLUTION_N = 2.0
DIRECTIONS = {'+y': 1.0, '-y': -1.0}     # the push's direction: its sign along world y
WALK_PATTERN = 'forward'
WALK_PUSH_T_S = 4.0                     # walking alone: mid-walk (the pattern starts walking at 0.5 s)


def survives_carrying(scenario_name: str, mode: str, force_n: float, t_s: float, after_s: float,
                      agent: str = 'follower', direction: float = 1.0,
                      push_duration_s: float = PUSH_DURATION_S) -> bool:
    """Whether the robots, IS-MPC in ``mode``, are still up and still carrying after ``agent`` is pushed by
    ``force_n`` towards ``direction`` * y for ``push_duration_s``."""
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import FaultSpec, load_scenario

    base = load_scenario(scenario_name)
    push = FaultSpec('push', t_s, agent, push_duration_s, (0.0, direction * float(force_n), 0.0))
    scenario = dataclasses.replace(base, faults=(push,), duration_s=t_s + after_s)

    def configure(roles):
        for role in roles.values():
            role.agent.set_mpc_state(mode)

    m = run_inprocess(scenario, configure=configure)
    return bool(m['completed']) and not m['hands_opened_s']


def survives_walking(mode: str, force_n: float, t_s: float, after_s: float, direction: float = 1.0,
                     push_duration_s: float = PUSH_DURATION_S) -> bool:
    """Whether one G1 walking alone (IS-MPC in ``mode``) stays up after a push of ``force_n`` towards
    ``direction`` * y for ``push_duration_s``."""
    from coop_sim import walk_bench

    push = walk_bench.Push(t_s, push_duration_s, (0.0, direction * float(force_n), 0.0))
    total_s = sum(seg[0] for seg in walk_bench.PATTERNS[WALK_PATTERN]) + walk_bench.STAND_S
    m = walk_bench.run(WALK_PATTERN, progress=False, mpc_state=mode, push=push,
                       duration_scale=min(1.0, (t_s + after_s) / total_s))
    return not m['fallen']


def largest_push(label: str, trial: Callable[[float], bool], max_n: float,
                 push_duration_s: float = PUSH_DURATION_S) -> float:
    """The largest force ``trial`` survives (bisection to ``RESOLUTION_N``; ``max_n`` when that one is survived),
    printing each trial (``push_duration_s``: how long each push lasts, for the impulse printed)."""
    lo, hi = 0.0, max_n
    if trial(hi):
        print(f'{label}: survives the largest push tried, {hi:.0f} N', flush=True)
        return hi
    while hi - lo > RESOLUTION_N:
        mid = 0.5 * (lo + hi)
        ok = trial(mid)
        print(f'  {label}: {mid:6.1f} N -> {"survived" if ok else "fell"}', file=sys.stderr, flush=True)
        lo, hi = (mid, hi) if ok else (lo, mid)
    print(f'{label}: largest lateral push survived {lo:.0f} N over {push_duration_s:g} s '
          f'({lo * push_duration_s:.1f} N s)', flush=True)
    return lo


def _both_directions(label: str, trial: Callable[[float, float], bool], max_n: float,
                     push_duration_s: float) -> dict[str, float]:
    return {name: largest_push(f'{label} towards {name}', lambda f, d=d: trial(f, d), max_n, push_duration_s)
            for name, d in DIRECTIONS.items()}


def push_sweep(scenario_name: str, modes: Sequence[str], t_s: float, after_s: float, max_n: float,
               agent: str = 'follower', walking: bool = True,
               json_path: pathlib.Path | str | None = None,
               push_duration_s: float = PUSH_DURATION_S) -> dict[str, dict]:
    """``{mode: {carrying_n, walking_n, carrying_by_direction_n, walking_by_direction_n}}`` (the first two: the
    smaller of the +y and -y results; ``walking_n`` None when ``walking`` is False), written to ``json_path`` when
    given, with the ratio of each mode to the first one printed; every push lasts ``push_duration_s``."""
    results: dict[str, dict] = {}
    for mode in modes:
        carrying = _both_directions(f'{mode} carrying ({agent} pushed)',
                                    lambda f, d, mode=mode: survives_carrying(scenario_name, mode, f, t_s, after_s,
                                                                               agent, d, push_duration_s),
                                    max_n, push_duration_s)
        walk = (_both_directions(f'{mode} walking alone',
                                 lambda f, d, mode=mode: survives_walking(mode, f, WALK_PUSH_T_S, after_s, d,
                                                                          push_duration_s),
                                 max_n, push_duration_s)
                if walking else {})
        results[mode] = mode_result(carrying, walk)
    print_side_by_side(results)
    if json_path:
        pathlib.Path(json_path).write_text(json.dumps(results, indent=2))
    return results


def mode_result(carrying_by_direction_n: dict[str, float], walking_by_direction_n: dict[str, float]) -> dict:
    """One mode's entry: ``carrying_n`` and ``walking_n`` are the pushes survived in every direction (``walking_n``
    None without a walking sweep), beside the results per direction."""
    return {'carrying_n': min(carrying_by_direction_n.values()),
            'walking_n': min(walking_by_direction_n.values()) if walking_by_direction_n else None,
            'carrying_by_direction_n': dict(carrying_by_direction_n),
            'walking_by_direction_n': dict(walking_by_direction_n)}


def print_side_by_side(results: dict[str, dict]) -> None:
    """One line per mode: carrying and walking-alone pushes and their ratio to the first mode's."""
    first = next(iter(results.values()), None)
    for mode, r in results.items():
        parts = []
        for key in ('carrying_n', 'walking_n'):
            if r[key] is None:
                continue
            ratio = r[key] / first[key] if first[key] else float('nan')
            parts.append(f'{key} {r[key]:5.0f} N (x{ratio:.2f})')
        print(f'{mode:>10}: ' + '   '.join(parts), flush=True)
