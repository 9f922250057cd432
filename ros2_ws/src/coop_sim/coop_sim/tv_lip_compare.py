"""The time-varying LIP from the measured vertical hand force against the paper's nominal one, side by side.

An extension beyond the paper (its future work, ref. [20]; :attr:`coop_control.agent.AgentParams.lip_force`). Each
case runs twice in process, every robot with ``lip_force = 'nominal'`` and then ``'measured'``; per robot it reports
the ZMP margin to the edge of the support polygon (the contact ZMP against the soles in contact, positive inside:
minimum and 1st percentile), the CoM tracking error (measured CoM against the whole-body QP's CoM reference, RMS
and max), falls, the grasp, and the largest hand-force deviation from the rest force and roll (the two hands'
vertical deviations apart) that the grasp guard judges, and the eta the IS-MPC predicted with at the end.

Cases: ``mass_up`` / ``mass_down`` (a carry at 0.05 m/s, the table's mass 10 -> 16 / 4 kg at t = 8 s),
``s4`` (the leader's lift, the bundled scenario) and ``human_load`` (a human leader lets half of its share of the
weight go at t = 8 s).
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
from collections.abc import Sequence

import numpy as np

from coop_control.carrier_role import CarrierRole
from coop_sim.coop_world import CoopWorld
from coop_sim.inprocess import run_inprocess
from coop_sim.metrics import TRACKING_SKIP_S, contact_zmp_xy, support_margin_m
from coop_sim.scenario import Scenario, load_scenario, parse_scenario

LIP_FORCES = ('nominal', 'measured')
CASES = ('mass_up', 'mass_down', 's4', 'human_load')
FAULT_T_S = 8.0
CONTACT_FORCE_N = 5.0      # a sole carrying at least this much is part of the support polygon

_CARRY = {'object': {'kind': 'table', 'mass': 10.0}, 'duration': 16.0, 'seed': 0}
_WALK = [[0.0, 0.0, 0.0, 0.0], [1.0, 0.05, 0.0, 0.0]]


def case_scenario(name: str) -> Scenario:
    """The scenario of a case (module doc)."""
    if name in ('mass_up', 'mass_down'):
        mass = 16.0 if name == 'mass_up' else 4.0
        return parse_scenario(dict(_CARRY, name=f'tv_lip_{name}', leader={'kind': 'robot', 'velocity_profile': _WALK},
                                   faults=[{'t': FAULT_T_S, 'kind': 'object_mass', 'mass': mass}]))
    if name == 's4':
        return load_scenario('s4')
    if name == 'human_load':
        return parse_scenario(dict(_CARRY, name='tv_lip_human_load',
                                   leader={'kind': 'human', 'velocity_profile': _WALK},
                                   faults=[{'t': FAULT_T_S, 'kind': 'human_load', 'share': 0.5}]))
    raise ValueError(f'case: expected one of {", ".join(CASES)}, got {name!r}')


def sole_corners_xy(world: CoopWorld, agent: str, in_contact: Sequence[bool]) -> np.ndarray:
    """(4 k, 2) corners of the sole boxes in contact (MuJoCo foot geoms: centre, orientation, half sizes)."""
    m, d = world.model, world.data
    out = []
    for k, g in enumerate(world.robots[agent].foot_geoms):
        if not in_contact[k]:
            continue
        half = m.geom_size[g][:2]
        rot = d.geom_xmat[g].reshape(3, 3)[:2, :2]
        for sx, sy in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
            out.append(d.geom_xpos[g][:2] + rot @ (half * [sx, sy]))
    return np.array(out)


class _Recorder:
    """Per robot, every tick after TRACKING_SKIP_S: ZMP margin, CoM error, guard forces (module doc)."""

    def __init__(self):
        self.roles: dict[str, CarrierRole] = {}
        self.margin: dict[str, list[tuple[float, float]]] = {}      # (t, margin)
        self.com_error: dict[str, list[tuple[float, float]]] = {}   # (t, error)
        self.deviation: dict[str, list[tuple[float, float, float]]] = {}

    def on_tick(self, world: CoopWorld, outputs: dict) -> None:
        if world.time_s < TRACKING_SKIP_S:
            return
        for agent, out in outputs.items():
            if out is None or agent not in world.robots:
                continue
            wrenches = world.foot_contact_wrenches(agent)
            contact = wrenches[:, 2] > CONTACT_FORCE_N
            if contact.any():
                zmp = contact_zmp_xy(wrenches)
                margin = support_margin_m(zmp, sole_corners_xy(world, agent, contact))
                self.margin.setdefault(agent, []).append((world.time_s, margin))
            err = np.asarray(out.tick.com_m[:2]) - np.asarray(out.tick.com_ref_m[:2])
            self.com_error.setdefault(agent, []).append((world.time_s, float(np.hypot(*err))))
            role = self.roles.get(agent)
            if role is not None and not out.open_hands:
                dev = out.hand_forces_world - role.nominal_hand_force_world
                self.deviation.setdefault(agent, []).append(
                    (world.time_s, float(np.max(np.linalg.norm(dev, axis=1))), abs(float(dev[0, 2] - dev[1, 2]))))


def _figures(margin_m: np.ndarray, com_error_m: np.ndarray) -> dict:
    if margin_m.size == 0 or com_error_m.size == 0:
        return dict.fromkeys(('zmp_margin_min_m', 'zmp_margin_p1_m', 'com_error_rms_m', 'com_error_max_m'), np.nan)
    return {'zmp_margin_min_m': float(np.min(margin_m)), 'zmp_margin_p1_m': float(np.percentile(margin_m, 1)),
            'com_error_rms_m': float(np.sqrt(np.mean(com_error_m**2))), 'com_error_max_m': float(np.max(com_error_m))}


def run_case(scenario: Scenario, lip_force: str, duration_s: float | None = None, grasp_guard: bool = True) -> dict:
    """One run with every robot's ``lip_force`` set; the figures of the module doc, per robot. ``grasp_guard=False``
    (a diagnosis, not a configuration to carry with): the robots' grasp guards never let go, so that what the LIP
    does after a load change shows where the guard would open."""
    if lip_force not in LIP_FORCES:
        raise ValueError(f'lip_force: expected one of {", ".join(LIP_FORCES)}, got {lip_force!r}')
    rec = _Recorder()

    def configure(roles: dict[str, CarrierRole]) -> None:
        rec.roles = dict(roles)
        for role in roles.values():
            role.agent.p = dataclasses.replace(role.agent.p, lip_force=lip_force)
            if not grasp_guard:
                role.grasp_guard.params = dataclasses.replace(role.grasp_guard.params, enabled=False)

    metrics = run_inprocess(scenario, duration_s, configure=configure, on_tick=rec.on_tick)
    agents = {}
    fault_t = min((f.t_s for f in scenario.faults), default=None)
    for agent in rec.com_error:
        margin = np.array(rec.margin.get(agent, [(np.nan, np.nan)]))
        err = np.array(rec.com_error[agent])
        dev = np.array(rec.deviation.get(agent, [(np.nan, np.nan, np.nan)]))
        agents[agent] = _figures(margin[:, 1], err[:, 1])
        if fault_t is not None:       # the same figures from the fault on
            after = {f'{k}_after_fault': v for k, v in _figures(margin[margin[:, 0] >= fault_t, 1],
                                                                 err[err[:, 0] >= fault_t, 1]).items()}
            agents[agent].update(after)
        agents[agent].update({
            'fallen': bool(metrics['fallen'].get(agent, False)),
            'hand_deviation_max_n': float(np.nanmax(dev[:, 1])), 'hand_roll_max_n': float(np.nanmax(dev[:, 2])),
            'tick_ms_p50': float(metrics['timing_ms'][agent]['tick']['p50']),
            'eta_end_per_s': float(rec.roles[agent].agent.mpc.eta_now) if agent in rec.roles else np.nan,
            'observer_eta_end_per_s': float(rec.roles[agent].agent.observer.lip.eta) if agent in rec.roles else np.nan,
            'eta_profile_updates': int(rec.roles[agent].agent.lip_profile_updates) if agent in rec.roles else 0,
        })
    return {'lip_force': lip_force, 'grasp_guard': grasp_guard, 'completed': bool(metrics['completed']),
            'end_reason': metrics['end_reason'],
            'grasp_kept': bool(metrics['grasp_kept']), 'hands_opened_s': dict(metrics.get('hands_opened_s', {})),
            'sim_time_s': float(metrics['sim_time_s']), 'agents': agents}


def compare(cases: Sequence[str] = CASES, duration_s: float | None = None, out: pathlib.Path | None = None,
            progress=None, grasp_guard: bool = True) -> dict:
    """Every case with the nominal and the measured f_z; written to ``out`` (JSON) when given."""
    results = {}
    for name in cases:
        scenario = case_scenario(name)
        results[name] = {}
        for lip_force in LIP_FORCES:
            results[name][lip_force] = run_case(scenario, lip_force, duration_s, grasp_guard)
            if progress is not None:
                progress(f'{name} {lip_force}: {results[name][lip_force]["end_reason"]}')
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(results, indent=1))
    return results


def table(results: dict) -> str:
    """The figures as a text table: one row per case, robot and f_z model (ZMP and CoM figures from the fault on
    where the case has one)."""
    head = (f'{"case":<11}{"robot":<10}{"f_z":<9}{"end":<14}{"grasp":<6}{"fall":<5}{"zmp min mm":>11}'
            f'{"zmp p1 mm":>10}{"com rms mm":>11}{"com max mm":>11}{"dev N":>7}{"roll N":>7}{"tick ms":>8}')
    rows = [head, '-' * len(head)]
    for name, runs in results.items():
        for lip_force, r in runs.items():
            for agent, a in r['agents'].items():
                suffix = '_after_fault' if 'zmp_margin_min_m_after_fault' in a else ''
                a = dict(a, **{k: a[k + suffix] for k in ('zmp_margin_min_m', 'zmp_margin_p1_m', 'com_error_rms_m',
                                                          'com_error_max_m')})
                rows.append(f'{name:<11}{agent:<10}{lip_force:<9}{r["end_reason"][:13]:<14}'
                            f'{"yes" if r["grasp_kept"] else "no":<6}{"yes" if a["fallen"] else "no":<5}'
                            f'{1e3 * a["zmp_margin_min_m"]:>11.1f}{1e3 * a["zmp_margin_p1_m"]:>10.1f}'
                            f'{1e3 * a["com_error_rms_m"]:>11.1f}{1e3 * a["com_error_max_m"]:>11.1f}'
                            f'{a["hand_deviation_max_n"]:>7.1f}{a["hand_roll_max_n"]:>7.1f}{a["tick_ms_p50"]:>8.2f}')
    return '\n'.join(rows)

