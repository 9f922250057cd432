"""Run every bundled scenario (s1..s4, h1, ...) and write a report table with the figures linked.

Usage: scripts/run_all_scenarios.sh --out DIR [--inprocess] [--only s2,s4] [--no-snapshots]

Each scenario runs in DIR/<name>/ through scripts/run_scenario.py (sim, leader and follower as three
processes; the real thing) or, with --inprocess, scripts/run_inprocess.py (one process, no ROS), one
after the other. DIR/report.md gets one row per scenario: completed / end reason, falls, grasp kept,
object path RMSE, follower velocity RMSE, footprint-obstacle and object-obstacle clearance, real-time
factor, wall time, and links to velocity.png, footsteps.png and snapshots.png. DIR/summary.json holds
the same numbers. Exit status 0 when every scenario completed.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

SCRIPTS = pathlib.Path(__file__).resolve().parent
FIGURES = ('velocity.png', 'footsteps.png', 'snapshots.png')


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='run_all_scenarios.sh', description=__doc__.split('\n\n')[0],
                                epilog='\n\n'.join(__doc__.split('\n\n')[1:]),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory (one folder per scenario)')
    p.add_argument('--inprocess', action='store_true', help='one process per scenario, no ROS (faster)')
    p.add_argument('--only', default='', help='comma-separated scenario names (default: every bundled one)')
    p.add_argument('--no-snapshots', action='store_true', help='skip the offscreen renders')
    p.add_argument('--timeout', type=float, default=1800.0, help='wall-clock limit per scenario (s)')
    return p


def _fmt(value, digits: int = 3) -> str:
    if value is None:
        return '-'
    if isinstance(value, bool):
        return 'yes' if value else 'no'
    if isinstance(value, float):
        return f'{value:.{digits}f}'
    return str(value)


def row_of(name: str, metrics: dict | None, wall_s: float, out: pathlib.Path, note: str = '') -> dict:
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
    }


def report_md(rows: list[dict], mode: str) -> str:
    lines = [f'# Scenario report ({mode})', '',
             '| scenario | completed | end | sim s | falls | grasp | path RMSE m | vel RMSE m/s | foot clearance m '
             '| object clearance m | RTF | wall s | figures |',
             '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        figs = ' '.join(f'[{f[:-4]}]({r["scenario"]}/{f})' for f in r['figures']) or '-'
        lines.append(f'| {r["scenario"]} | {_fmt(r["completed"])} | {r["end_reason"]} | {_fmt(r["sim_time_s"], 1)} '
                     f'| {r["falls"]} | {_fmt(r["grasp_kept"])} | {_fmt(r["object_path_rmse_m"])} '
                     f'| {_fmt(r["follower_velocity_rmse_mps"])} | {_fmt(r["min_obstacle_clearance_m"])} '
                     f'| {_fmt(r["object_obstacle_clearance_m"])} | {_fmt(r["realtime_factor"], 2)} '
                     f'| {_fmt(r["wall_s"], 0)} | {figs} |')
    lines += ['', 'foot clearance: smallest distance from a landed foot box to an obstacle footprint; object '
              'clearance: smallest distance between the object and the obstacles (MuJoCo geoms) over the run; '
              'vel RMSE over gait-cycle windows (metrics.json has the 1 s window value as well).', '']
    for r in rows:
        if 'snapshots.png' in r['figures'] or 'footsteps.png' in r['figures']:
            lines.append(f'## {r["scenario"]}')
            lines += [f'![{f}]({r["scenario"]}/{f})' for f in r['figures']]
            lines.append('')
    return '\n'.join(lines)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    sys.path.insert(0, str(SCRIPTS.parent / 'ros2_ws' / 'src' / 'coop_sim'))
    from coop_sim.scenario import bundled_scenarios

    names = [n for n in args.only.split(',') if n] or bundled_scenarios()
    unknown = sorted(set(names) - set(bundled_scenarios()))
    if unknown:
        print(f'run_all_scenarios: unknown scenario(s) {", ".join(unknown)} (bundled: '
              f'{", ".join(bundled_scenarios())})', file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ)
    env.setdefault('OMP_NUM_THREADS', '1')
    env.setdefault('OPENBLAS_NUM_THREADS', '1')
    env.setdefault('MUJOCO_GL', 'egl')
    runner = SCRIPTS / ('run_inprocess.py' if args.inprocess else 'run_scenario.py')
    mode = 'in process' if args.inprocess else 'three processes (run_scenario)'
    rows = []
    for k, name in enumerate(names, 1):
        out = args.out / name
        cmd = [sys.executable, str(runner), name, '--out', str(out)]
        if args.no_snapshots:
            cmd.append('--no-snapshots')
        print(f'[{k}/{len(names)}] {name}: {" ".join(cmd[1:])}', file=sys.stderr, flush=True)
        wall0 = time.monotonic()
        note = ''
        with open(args.out / f'{name}.log', 'w') as log:
            try:
                subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=args.timeout)
            except subprocess.TimeoutExpired:
                note = f'wall-clock limit {args.timeout:.0f} s'
        wall = time.monotonic() - wall0
        metrics_path = out / 'metrics.json'
        metrics = json.loads(metrics_path.read_text()) if metrics_path.exists() else None
        row = row_of(name, metrics, wall, args.out, note)
        rows.append(row)
        print(f'[{k}/{len(names)}] {name}: {row["end_reason"]} at {_fmt(row["sim_time_s"], 1)} s, path RMSE '
              f'{_fmt(row["object_path_rmse_m"])} m, RTF {_fmt(row["realtime_factor"], 2)}, {wall:.0f} s wall',
              file=sys.stderr, flush=True)
        (args.out / 'report.md').write_text(report_md(rows, mode))       # written as it goes
        (args.out / 'summary.json').write_text(json.dumps(rows, indent=1))
    print(f'run_all_scenarios: {args.out / "report.md"}', file=sys.stderr)
    return 0 if all(r['completed'] for r in rows) else 1


if __name__ == '__main__':
    sys.exit(main())
