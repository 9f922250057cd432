"""Run a scenario in one process without ROS (same world, roles and metrics as run_scenario.sh).

Usage: scripts/run_inprocess.sh SCENARIO [--out DIR] [--duration S] [--video]

For quick development loops and batches: no DDS, no message conversion. The three-process
``run_scenario.sh`` is what the project's figures come from.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from coop_control.agent import add_mpc_state_argument
from coop_sim.network import add_link_argument
from coop_sim.video import add_video_arguments


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='run_inprocess.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('scenario', help='bundled scenario name (s1, ...) or YAML path')
    p.add_argument('--out', type=pathlib.Path, default=None, help='directory for metrics.json, timeseries.npz, '
                   'velocity.png, footsteps.png, snapshots.png')
    p.add_argument('--duration', type=float, default=None, help='override the scenario duration (s)')
    p.add_argument('--follower-params', type=pathlib.Path, default=None, help="the follower's own YAML")
    p.add_argument('--progress', type=float, default=1.0, help='progress line every N sim seconds (0: none)')
    p.add_argument('--no-snapshots', action='store_true', help='skip snapshots.png (the offscreen render)')
    add_link_argument(p)
    add_mpc_state_argument(p)
    add_video_arguments(p)
    args = p.parse_args(argv)
    if args.video and args.out is None:
        p.error('--video needs --out')
    from coop_control.params import ParameterError
    from coop_sim.inprocess import run_inprocess
    from coop_sim.network import LinkOption, scenario_with_links
    from coop_sim.scenario import load_scenario

    try:
        scenario = load_scenario(args.scenario)
        links = [LinkOption.parse(t) for t in args.link]
        if links and args.out is not None:
            args.out.mkdir(parents=True, exist_ok=True)
        scenario = scenario_with_links(scenario, links, args.out / 'scenario.yaml' if args.out and links else None)
        metrics = run_inprocess(scenario, args.duration, args.out, args.follower_params, args.progress,
                                mpc_state=args.mpc_state)
    except (ParameterError, ValueError) as exc:
        print(f'run_inprocess: {exc}', file=sys.stderr)
        return 2
    if args.out is not None:
        from coop_sim.plots import run_figures

        for name, status in run_figures(args.out, scenario, snapshots=not args.no_snapshots).items():
            if status != 'ok':
                print(f'run_inprocess: {name} not written: {status}', file=sys.stderr)
        if args.video:
            from coop_sim.video import write_run_video

            write_run_video(args.out, scenario, args.video_size, 'run_inprocess')
    keys = ('completed', 'end_reason', 'realtime_factor', 'object_path_rmse_m', 'follower_velocity_rmse_mps',
            'follower_base_displacement_m')
    summary = {k: metrics.get(k) for k in keys}
    if 'network' in metrics:
        summary['network'] = metrics['network']
    print(json.dumps(summary, indent=1))
    return 0 if metrics['completed'] else 1


if __name__ == '__main__':
    sys.exit(main())
