"""A batch of scenario runs and its report: one row per scenario, figures linked.

:func:`run_all` runs each scenario in ``out/<name>/`` through a runner script (``run_scenario.py``: sim,
leader and follower as three processes; ``run_inprocess.py``: one process, no ROS), one after the other,
and keeps ``out/report.md`` (:func:`report_md`) and ``out/summary.json`` (the rows of :func:`row_of`)
up to date as it goes; with ``video`` each run also writes its ``run.mp4`` (:mod:`coop_sim.video`), linked
in the report.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time
from collections.abc import Sequence

from coop_sim.video import RUN_VIDEO

FIGURES = ('velocity.png', 'footsteps.png', 'snapshots.png')


def format_cell(value, digits: int = 3, significant: bool = False) -> str:
    """A value as a Markdown table cell: '-' for None, yes/no, floats to ``digits`` decimals (``significant``: that
    many significant digits), lists comma-joined ('none' when empty)."""
    if value is None:
        return '-'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, float):
        return f'{value:.{digits}g}' if significant else f'{value:.{digits}f}'
    if isinstance(value, list):
        return ','.join(str(v) for v in value) or 'none'
    return str(value)


def row_of(name: str, metrics: dict | None, wall_s: float, out: pathlib.Path, note: str = '') -> dict:
    """The report row of scenario ``name`` from its ``metrics.json`` (None: it wrote none, ``note`` says why)."""
    m = metrics or {}
    fallen = m.get('fallen') or {}
    return {
        'scenario': name,
        'completed': m.get('completed', False),
        'end_reason': m.get('end_reason', note or 'no metrics'),
        'sim_time_s': m.get('sim_time_s'),
        'falls': ', '.join(a for a, f in fallen.items() if f) or ('none' if fallen else '-'),
        'grasp_kept': m.get('grasp_kept'),
        'object_path_rmse_m': m.get('object_path_rmse_m'),
        'follower_velocity_rmse_mps': m.get('follower_velocity_rmse_mps'),
        'min_obstacle_clearance_m': m.get('min_obstacle_clearance_m'),
        'object_obstacle_clearance_m': m.get('object_obstacle_clearance_m'),
        'realtime_factor': m.get('realtime_factor'),
        'wall_s': wall_s,
        'figures': [f for f in FIGURES if (out / name / f).exists()],
        'video': RUN_VIDEO if (out / name / RUN_VIDEO).exists() else None,
    }


def report_md(rows: list[dict], mode: str) -> str:
    """``report.md``: the table of ``rows``, then each scenario's figures."""
    lines = [f'# Scenario report ({mode})', '',
             '| scenario | completed | end | sim s | falls | grasp | path RMSE m | vel RMSE m/s | foot clearance m '
             '| object clearance m | RTF | wall s | figures |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        links = [f'[{f[:-4]}]({r["scenario"]}/{f})' for f in r['figures']]
        if r.get('video'):
            links.append(f'[video]({r["scenario"]}/{r["video"]})')
        figs = ' '.join(links) or '-'
        lines.append(f'| {r["scenario"]} | {format_cell(r["completed"])} | {r["end_reason"]} '
                     f'| {format_cell(r["sim_time_s"], 1)} '
                     f'| {r["falls"]} | {format_cell(r["grasp_kept"])} | {format_cell(r["object_path_rmse_m"])} '
                     f'| {format_cell(r["follower_velocity_rmse_mps"])} | {format_cell(r["min_obstacle_clearance_m"])} '
                     f'| {format_cell(r["object_obstacle_clearance_m"])} | {format_cell(r["realtime_factor"], 2)} '
                     f'| {format_cell(r["wall_s"], 0)} | {figs} |')
    lines += ['', 'foot clearance: smallest distance from a landed foot box to an obstacle footprint; object '
              'clearance: smallest distance between the object and the obstacles (MuJoCo geoms) over the run; '
              'vel RMSE over gait-cycle windows (metrics.json has the 1 s window value as well).', '']
    for r in rows:
        if 'snapshots.png' in r['figures'] or 'footsteps.png' in r['figures'] or r.get('video'):
            lines.append(f'## {r["scenario"]}')
            if r.get('video'):
                lines.append(f'video: [{r["scenario"]}/{r["video"]}]({r["scenario"]}/{r["video"]})')
            lines += [f'![{f}]({r["scenario"]}/{f})' for f in r['figures']]
            lines.append('')
    return '\n'.join(lines)


def run_all(names: Sequence[str], out: pathlib.Path, runner: pathlib.Path, mode: str, snapshots: bool = True,
            timeout_s: float = 1800.0, video: bool = False) -> list[dict]:
    """Run each scenario with the ``runner`` script (its log in ``out/<name>.log``); returns the report rows.

    ``mode`` names the runner in the report's title; a run past ``timeout_s`` of wall clock is stopped;
    ``video``: the runner also writes the run's video (``--video``).
    """
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('OMP_NUM_THREADS', '1')
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    env.setdefault('MUJOCO_GL', 'egl')
    rows = []
    for k, name in enumerate(names, 1):
        run_dir = out / name
        cmd = [sys.executable, str(runner), name, '--out', str(run_dir)]
        if not snapshots:
            cmd.append('--no-snapshots')
        if video:
            cmd.append('--video')
        print(f'[{k}/{len(names)}] {name}: {" ".join(cmd[1:])}', file=sys.stderr, flush=True)
        wall0 = time.monotonic()
        note = ''
        with open(out / f'{name}.log', 'w') as log:
            try:
                subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=timeout_s)
            except subprocess.TimeoutExpired:
                note = f'wall-clock limit {timeout_s:.0f} s'
        wall = time.monotonic() - wall0
        metrics_path = run_dir / 'metrics.json'
        metrics = json.loads(metrics_path.read_text()) if metrics_path.exists() else None
        row = row_of(name, metrics, wall, out, note)
        rows.append(row)
        print(f'[{k}/{len(names)}] {name}: {row["end_reason"]} at {format_cell(row["sim_time_s"], 1)} s, path RMSE '
              f'{format_cell(row["object_path_rmse_m"])} m, RTF {format_cell(row["realtime_factor"], 2)}, '
              f'{wall:.0f} s wall',
              file=sys.stderr, flush=True)
        (out / 'report.md').write_text(report_md(rows, mode))
        (out / 'summary.json').write_text(json.dumps(rows, indent=1))
    return rows
