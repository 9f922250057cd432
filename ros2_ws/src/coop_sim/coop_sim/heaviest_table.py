"""The heaviest object a scenario's carry survives, per IS-MPC mode, and which joint limit ends it.

Each trial is the scenario in one process with the object's mass replaced (the agents learn the load from
their wrist sensors at the grasp, as always) and every robot's ``mpc_state`` set to the mode; survived = the
run completes (nobody fell, the grasp kept) and no hand let go. The sweep raises the mass in ``step_kg``
steps from ``start_kg`` until a trial fails (or ``max_kg``). Every tick the world's servo torques and joint
positions are compared with the robot's limits: a joint is *at its effort limit* when its torque is within
``EFFORT_AT_LIMIT`` of the limit, *at its position limit* within ``POSITION_MARGIN_RAD``; the joint that ends
a failed trial is the one most often at a limit over the ``FINAL_WINDOW_S`` before the first hand let go, or else
before the last ``FALLING_S`` of the run (a fall is detected when the pelvis is already low: the joints it sweeps
through on the way down are not what started it).
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys
from collections.abc import Sequence

import numpy as np

EFFORT_AT_LIMIT = 0.99          # |tau| / tau_max counted as saturated
POSITION_MARGIN_RAD = 0.02
FINAL_WINDOW_S = 1.0
FALLING_S = 0.5


class LimitLog:
    """Per tick and agent, which joints are at an effort or position limit (``on_tick`` of the in-process run)."""

    def __init__(self):
        self.t: list[float] = []
        self.effort: dict[str, list[np.ndarray]] = {}
        self.position: dict[str, list[np.ndarray]] = {}
        self.joint_names: tuple[str, ...] = ()

    def __call__(self, world, outputs) -> None:
        d = world.data
        self.t.append(world.time_s)
        for agent, r in world.robots.items():
            model = r.robot.model
            q = d.qpos[r.qpos_adr]
            self.joint_names = r.joint_names
            self.effort.setdefault(agent, []).append(np.abs(d.actuator_force[r.actuators])
                                                     >= EFFORT_AT_LIMIT * r.effort_limit)
            self.position.setdefault(agent, []).append((q <= model.lowerPositionLimit[7:] + POSITION_MARGIN_RAD)
                                                       | (q >= model.upperPositionLimit[7:] - POSITION_MARGIN_RAD))

    def fractions(self, since_s: float = -np.inf, until_s: float = np.inf) -> dict[str, float]:
        """``{'agent/joint (effort|position)': fraction of the ticks in [since_s, until_s] at that limit}``, non-zero
        only, largest first."""
        t = np.asarray(self.t)
        keep = (t >= since_s) & (t <= until_s)
        out = {}
        for kind, log in (('effort', self.effort), ('position', self.position)):
            for agent, rows in log.items():
                frac = np.asarray(rows)[keep].mean(axis=0) if keep.any() else np.zeros(len(self.joint_names))
                out.update({f'{agent}/{n} ({kind})': float(f) for n, f in zip(self.joint_names, frac, strict=True)
                            if f > 0})
        return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def trial(scenario_name: str, mass_kg: float, mode: str, duration_s: float | None = None) -> dict:
    """One carry of ``mass_kg``: survived, end reason, and the joints at a limit (whole run, and its final window)."""
    from coop_sim.inprocess import run_inprocess
    from coop_sim.scenario import load_scenario

    base = load_scenario(scenario_name)
    scenario = dataclasses.replace(base, object=dataclasses.replace(base.object, mass_kg=float(mass_kg)))

    def configure(roles):
        for role in roles.values():
            role.agent.set_mpc_state(mode)

    log = LimitLog()
    m = run_inprocess(scenario, duration_s, on_tick=log, configure=configure)
    # the carry ends where a guard let go, else before the fall (or the run's end)
    released_s = min(m['hands_opened_s'].values(), default=None)
    end_s = released_s if released_s is not None else (log.t[-1] if log.t else 0.0) - FALLING_S
    final = log.fractions(since_s=end_s - FINAL_WINDOW_S, until_s=end_s)
    opened = ', '.join(f'{agent} at {t:.2f} s' for agent, t in m['hands_opened_s'].items())
    return {'mass_kg': float(mass_kg), 'survived': bool(m['completed']) and not opened,
            'end_reason': m['end_reason'] if not m['completed'] or not opened else f'hands let go: {opened}',
            'limiting_joint': next(iter(final), None),
            'at_limit_final_window': dict(list(final.items())[:5]),
            'at_limit_run': dict(list(log.fractions().items())[:5])}


def heaviest_table(scenario_name: str, modes: Sequence[str], start_kg: float, step_kg: float = 1.0,
                   max_kg: float = 60.0, duration_s: float | None = None,
                   json_path: pathlib.Path | str | None = None) -> dict[str, dict]:
    """``{mode: {heaviest_kg, ended_by, trials}}``: the heaviest mass survived (None if ``start_kg`` already fails),
    the joint limit of the first failed trial, every trial; written to ``json_path`` when given."""
    results = {}
    for mode in modes:
        trials, mass = [], float(start_kg)
        while mass <= max_kg + 1e-9:
            r = trial(scenario_name, mass, mode, duration_s)
            trials.append(r)
            print(f'  {mode}: {mass:5.1f} kg -> {"carried" if r["survived"] else r["end_reason"]}'
                  f'  (most at a limit: {r["limiting_joint"]})', file=sys.stderr, flush=True)
            if not r['survived']:
                break
            mass += step_kg
        carried = [t['mass_kg'] for t in trials if t['survived']]
        failed = next((t for t in trials if not t['survived']), None)
        results[mode] = {'heaviest_kg': max(carried) if carried else None,
                         'ended_by': failed['limiting_joint'] if failed else None, 'trials': trials}
        print(f'{mode:>10}: heaviest carried {results[mode]["heaviest_kg"]} kg, ended by {results[mode]["ended_by"]}',
              flush=True)
    if json_path:
        pathlib.Path(json_path).write_text(json.dumps(results, indent=2))
    return results
