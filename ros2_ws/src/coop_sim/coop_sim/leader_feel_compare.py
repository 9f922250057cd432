"""The leader that paces its task by what it feels of the follower, on against off, in process (no ROS).

Each case runs twice on the same scenario and seed, the leader's ``feel`` on and off
(:class:`coop_control.follower_feel.FollowerFeelParams`), and reports per run: the peak force on the leader's hands
(the largest |f_i - f_bar_i| of a hand, what its grasp guard judges, and the largest horizontal pull of both), who
fell, whether every hand kept the object, the object's distance to the task's path after the fault (RMS and worst;
the path, not the schedule: a paced leader carries the object along it later), how far the task fell behind, and
after a block the recovery time to the task's speed (from the block's end until the leader's task is back at full
pace for ``RECOVERED_FOR_S``; the paper's leader never leaves it: 0).

Cases (:data:`CASES`): ``blocked`` (s1, the follower's way blocked at 4 s for 3 s), ``crash`` (s1, the follower's
process stops at 4 s), ``lag`` (s1 with a follower whose hands are ten times as damped: a slow follower), and the
normal ``s1`` .. ``s4`` (path RMSE and follower velocity RMSE of the paper's metrics), and ``n3`` (n3_long_table,
two followers: not among the default cases). The runs are deterministic:
one run per arm.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
from collections.abc import Callable

import numpy as np

from coop_control.admittance import FOLLOWER_ADMITTANCE
from coop_control.follower_feel import FollowerFeelParams
from coop_sim.inprocess import run_inprocess
from coop_sim.scenario import FaultSpec, Scenario, load_scenario
from coop_sim.scenario_report import format_cell

RECOVERED_FOR_S = 2.0          # the task back at full pace this long after a block: recovered
LAG_DAMPING_FACTOR = 10.0      # the lagging follower's hand damping against the paper's


def _blocked(s: Scenario) -> Scenario:
    return dataclasses.replace(s, faults=(FaultSpec('follower_blocked', 4.0, agent='follower', duration_s=3.0),),
                               duration_s=18.0)


def _crash(s: Scenario) -> Scenario:
    return dataclasses.replace(s, faults=(FaultSpec('follower_crash', 4.0, agent='follower'),), duration_s=10.0)


def _lag(s: Scenario) -> Scenario:
    damping = tuple(LAG_DAMPING_FACTOR * c for c in FOLLOWER_ADMITTANCE.damping_nspm)
    return dataclasses.replace(s, follower_admittance=dataclasses.replace(FOLLOWER_ADMITTANCE, damping_nspm=damping),
                               duration_s=20.0)


CASES: dict[str, tuple[str, Callable[[Scenario], Scenario] | None]] = {
    'blocked': ('s1', _blocked), 'crash': ('s1', _crash), 'lag': ('s1', _lag),
    's1': ('s1', None), 's2': ('s2', None), 's3': ('s3', None), 's4': ('s4', None),
    'n3': ('n3_long_table', None),
}
DEFAULT_CASES = ('blocked', 'crash', 'lag', 's1', 's2', 's3', 's4')
FAULT_CASES = ('blocked', 'crash', 'lag')


def case_scenario(case: str, feel: bool) -> Scenario:
    """The scenario of ``case`` with the leader's ``feel`` on or off."""
    if case not in CASES:
        raise ValueError(f'case: expected one of {", ".join(CASES)}, got {case!r}')
    name, change = CASES[case]
    s = load_scenario(name)
    if change is not None:
        s = change(s)
    return dataclasses.replace(s, leader=dataclasses.replace(s.leader, feel=FollowerFeelParams(enabled=feel)))


def distance_to_path_m(object_xy: np.ndarray, path_xy: np.ndarray) -> np.ndarray:
    """Each point's distance to the polyline ``path_xy`` (n, 2)."""
    a, b = path_xy[:-1], path_xy[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-18)
    out = np.empty(len(object_xy))
    for i, p in enumerate(object_xy):
        u = np.clip(np.sum((p - a) * ab, axis=1) / length2, 0.0, 1.0)
        out[i] = float(np.min(np.linalg.norm(a + u[:, None] * ab - p, axis=1)))
    return out


def recovery_time_s(t: np.ndarray, pace: np.ndarray, from_s: float, hold_s: float = RECOVERED_FOR_S) -> float | None:
    """From ``from_s`` until the leader's task is back at full pace and stays there ``hold_s`` (None: not within the
    run)."""
    run_from = None
    for k in np.flatnonzero(t >= from_s - 1e-9):
        if pace[k] >= 1.0:
            run_from = t[k] if run_from is None else run_from
            if t[k] - run_from + 1e-9 >= hold_s:
                return float(run_from - from_s)
        else:
            run_from = None
    return None


def trace_path(out: pathlib.Path, case: str, feel: bool) -> pathlib.Path:
    return out / f'{case}_{"on" if feel else "off"}.npz'


def run_case(case: str, feel: bool, out: pathlib.Path | None = None, trace: dict | None = None) -> dict:
    """One run of ``case``; returns its row (:func:`summarise`) and, with ``out``, saves its trace there (and into
    ``trace``, a dict, when given)."""
    scenario = case_scenario(case, feel)
    roles: dict = {}
    rows: list[tuple] = []

    def on_tick(world, outputs):
        leader = roles['leader']
        o = outputs.get('leader')
        pos, _ = world.object_pose()
        forces = o.hand_forces_world if o is not None else np.full((2, 3), np.nan)
        tau = leader.task_time_s(world.time_s)
        rows.append((world.time_s, pos[0], pos[1], *forces.ravel(), *leader.nominal_hand_force_world.ravel(),
                     leader.feel.drag_n, leader.feel.pace, tau, float(np.hypot(*scenario.velocity_at(tau)[:2])),
                     *leader.feel.velocity_xy, leader.feel.holds))

    metrics = run_inprocess(scenario, on_tick=on_tick, configure=roles.update)
    r = np.array(rows)
    arrays = dict(t=r[:, 0], object_xy=r[:, 1:3], hand_forces=r[:, 3:9].reshape(-1, 2, 3),
                  rest_forces=r[:, 9:15].reshape(-1, 2, 3), drag_n=r[:, 15], pace=r[:, 16], task_time_s=r[:, 17],
                  task_speed_mps=r[:, 18], stance_velocity_xy=r[:, 19:21], holds=r[:, 21],
                  metrics=np.array(json.dumps({k: metrics.get(k) for k in METRIC_KEYS})))
    if trace is not None:
        trace.update(arrays)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(trace_path(out, case, feel), **arrays)
    return summarise(case, feel, arrays)


METRIC_KEYS = ('completed', 'end_reason', 'fallen', 'grasp_kept', 'object_path_rmse_m', 'follower_velocity_rmse_mps',
               'sim_time_s')
JUDGED_FROM_S = 0.6     # the hands' rest forces are the weighed ones from the settle time (0.5 s) on


def summarise(case: str, feel: bool, trace: dict) -> dict:
    """A run's row (module doc) from its trace."""
    scenario = case_scenario(case, feel)
    metrics = json.loads(str(trace['metrics']))
    t, obj, forces, rest = trace['t'], trace['object_xy'], trace['hand_forces'], trace['rest_forces']
    judged = t >= JUDGED_FROM_S
    dev = np.linalg.norm(forces - rest, axis=2)[judged]
    pull = np.linalg.norm((forces - rest)[:, :, :2].sum(axis=1), axis=1)[judged]
    fault_t = min((f.t_s for f in scenario.faults), default=0.0)
    after = t >= fault_t - 1e-9
    path = scenario.reference_path(np.arange(0.0, scenario.duration_s + 1e-9, 0.01))[:, :2]
    dist = distance_to_path_m(obj[after], path)
    row = {
        'case': case, 'feel': feel, 'completed': metrics['completed'], 'end_reason': metrics['end_reason'],
        'fallen': [a for a, f in metrics['fallen'].items() if f], 'grasp_kept': metrics['grasp_kept'],
        'peak_hand_force_n': float(np.nanmax(dev)), 'peak_pull_n': float(np.nanmax(pull)),
        'path_error_after_fault_rms_m': float(np.sqrt(np.mean(dist ** 2))),
        'path_error_after_fault_max_m': float(dist.max()),
        'task_behind_s': float(t[-1] - trace['task_time_s'][-1]), 'holds': int(trace['holds'][-1]),
        'object_path_rmse_m': metrics['object_path_rmse_m'],
        'follower_velocity_rmse_mps': metrics.get('follower_velocity_rmse_mps'),
        'sim_time_s': metrics['sim_time_s'],
    }
    blocks = [f for f in scenario.faults if f.kind == 'follower_blocked']
    if blocks:
        row['recovery_s'] = recovery_time_s(t, trace['pace'], blocks[0].t_s + blocks[0].duration_s)
    return row


def summarise_traces(cases: list[str], out: pathlib.Path) -> list[dict]:
    """The rows of the traces :func:`compare` saved in ``out``."""
    rows = []
    for case in cases:
        for feel in (True, False):
            with np.load(trace_path(out, case, feel)) as data:
                rows.append(summarise(case, feel, {k: data[k] for k in data.files}))
    return rows


# what the unit tests replay (tests/data/follower_feel_profiles.npz): the leader's filtered hand forces, their rest
# forces and its task's stance-centre velocity over these windows of these runs (the feel off: what it feels of the
# follower while it does not answer; the blocked run on as well: what it feels while it does)
WALKING_FROM_S = 0.6      # the leader walks (its feel ticks) from its settle time, 0.5 s
PROFILES = {'normal': ('s1', False, 30.0), 'blocked': ('blocked', False, 10.0), 'crash': ('crash', False, 6.0),
            'blocked_on': ('blocked', True, 18.0)}


def record_profiles(path: pathlib.Path, traces: pathlib.Path | None = None, log: Callable[[str], None] = print) -> None:
    """Save :data:`PROFILES`, float32 (forces as float16: 0.02 N at 30 N), into ``path``: from the runs' traces in
    ``traces`` (what :func:`compare` saved), else from runs made now."""
    arrays = {}
    for name, (case, feel, until_s) in PROFILES.items():
        saved = trace_path(traces, case, feel) if traces is not None else None
        if saved is not None and saved.exists():
            with np.load(saved) as data:
                trace = {k: data[k] for k in data.files}
        else:
            trace = {}
            log(json.dumps(run_case(case, feel, trace=trace)))
        t = trace['t']
        keep = ((t >= WALKING_FROM_S) & (t <= until_s + 1e-9)
                & np.all(np.isfinite(trace['hand_forces']), axis=(1, 2)))
        arrays[f'{name}_t'] = t[keep].astype(np.float32)
        arrays[f'{name}_hand_forces'] = trace['hand_forces'][keep].astype(np.float16)
        arrays[f'{name}_rest_forces'] = trace['rest_forces'][keep][0].astype(np.float32)   # the weighed f_bar
        arrays[f'{name}_velocity_xy'] = trace['stance_velocity_xy'][keep].astype(np.float32)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **arrays)


TABLE_KEYS = ('case', 'feel', 'end_reason', 'fallen', 'grasp_kept', 'peak_hand_force_n', 'peak_pull_n',
              'path_error_after_fault_rms_m', 'recovery_s', 'task_behind_s', 'object_path_rmse_m',
              'follower_velocity_rmse_mps')


def table(rows: list[dict]) -> str:
    """The rows as a Markdown table."""
    lines = ['| ' + ' | '.join(TABLE_KEYS) + ' |', '|' + '---|' * len(TABLE_KEYS)]
    lines += ['| ' + ' | '.join(('on' if r['feel'] else 'off') if k == 'feel'
                                else format_cell(r.get(k), 4, significant=True) for k in TABLE_KEYS) + ' |'
              for r in rows]
    return '\n'.join(lines)


def compare(cases: list[str], out: pathlib.Path, log: Callable[[str], None] = print) -> list[dict]:
    """Every case on then off; ``out/leader_feel.json`` and ``out/leader_feel.md`` (the table), traces alongside."""
    rows = []
    for case in cases:
        for feel in (True, False):
            row = run_case(case, feel, out)
            log(json.dumps(row))
            rows.append(row)
    write_tables(rows, out)
    return rows


def write_tables(rows: list[dict], out: pathlib.Path) -> None:
    """``out/leader_feel.json`` (the rows) and ``out/leader_feel.md`` (the table)."""
    out.mkdir(parents=True, exist_ok=True)
    (out / 'leader_feel.json').write_text(json.dumps(rows, indent=1))
    (out / 'leader_feel.md').write_text(table(rows) + '\n')
