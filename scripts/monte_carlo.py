"""Monte Carlo evaluation: random scenarios within the envelope, each run in lockstep, and a summary.

Usage: scripts/monte_carlo.sh --runs N --out DIR [--seed S] [--ros] [--duration S]

Each run's scenario and metrics go to DIR/run_NNN/; DIR/summary.json (runs, successes, failures,
distributions of the path and velocity errors) and DIR/summary.md (a table). Runs use the
one-process lockstep runner (same world, roles and metrics as the nodes; no DDS); ``--ros`` runs
each through scripts/run_scenario.sh instead (three processes, slower).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='monte_carlo.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('--runs', type=int, required=True, help='number of random scenarios')
    p.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    p.add_argument('--seed', type=int, default=0, help='seed of the scenario generator (default 0)')
    p.add_argument('--ros', action='store_true', help='run each scenario with three ROS processes')
    p.add_argument('--duration', type=float, default=None, help='cut every run to this many seconds')
    p.add_argument('--mass', type=float, nargs=2, default=(5.0, 15.0), metavar=('MIN', 'MAX'),
                   help="object mass range, kg (default 5 15: the issue's envelope)")
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.runs < 1:
        parser.error(f'--runs must be at least 1, got {args.runs}')
    if args.duration is not None and not args.duration > 0:
        parser.error('--duration must be positive')
    if not 0 < args.mass[0] <= args.mass[1]:
        parser.error(f'--mass needs 0 < MIN <= MAX, got {args.mass}')
    import numpy as np
    import yaml

    from coop_sim.inprocess import run_inprocess
    from coop_sim.montecarlo import Envelope, random_scenario, success, summarize, summary_markdown
    from coop_sim.scenario import parse_scenario

    args.out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    envelope = Envelope(mass_kg=tuple(args.mass))
    runs = []
    wall0 = time.monotonic()
    for i in range(args.runs):
        data = random_scenario(rng, i, envelope)
        run_dir = args.out / f'run_{i:03d}'
        run_dir.mkdir(exist_ok=True)
        path = run_dir / 'scenario.yaml'
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        if args.ros:
            cmd = [sys.executable, str(ROOT / 'run_scenario.py'), str(path), '--out', str(run_dir), '--no-record']
            if args.duration is not None:
                cmd += ['--duration', str(args.duration)]
            env = dict(os.environ, OMP_NUM_THREADS='1', OPENBLAS_NUM_THREADS='1')
            subprocess.run(cmd, env=env, capture_output=True, text=True)
            metrics_path = run_dir / 'metrics.json'
            metrics = json.loads(metrics_path.read_text()) if metrics_path.exists() else {'end_reason': 'no metrics'}
        else:
            metrics = run_inprocess(parse_scenario(data, str(path)), args.duration, out=run_dir)
        runs.append({'name': data['name'], 'scenario': data, 'metrics': metrics})
        ok = success(metrics)
        print(f'[{i + 1}/{args.runs}] {data["name"]}: {"ok" if ok else metrics.get("end_reason")} '
              f'({metrics.get("sim_time_s", 0):.1f} s sim, {time.monotonic() - wall0:.0f} s wall so far)',
              file=sys.stderr, flush=True)
    summary = summarize(runs)
    summary['seed'] = args.seed
    summary['mode'] = 'ros' if args.ros else 'inprocess'
    summary['envelope'] = {'mass_kg': list(args.mass), 'max_speed_mps': envelope.max_speed_mps,
                           'max_yaw_rate_rps': envelope.max_yaw_rate_rps}
    (args.out / 'summary.json').write_text(json.dumps(summary, indent=2))
    (args.out / 'summary.md').write_text(summary_markdown(summary, runs))
    print(f'monte_carlo: {summary["successes"]}/{summary["runs"]} succeeded; {args.out / "summary.md"}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
