"""The figures of a run from its recording alone (no sim output needed).

Usage: scripts/plot_run.sh FILE.mcap --out DIR [--salvage]

Reads ``/leader/gait_state``, ``/follower/gait_state`` (CoM, delta_p), ``/object/pose`` and the
``footstep_plan`` topics, by their header stamps (sim time), and writes DIR/velocity.png (the paper's
Fig. 5, with the object's measured velocity as reference) and DIR/footsteps.png (every planned
support footstep of each agent, and the object's path).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent


def _stamp_s(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def series_from_recording(path: pathlib.Path, salvage: bool = False) -> tuple[dict, dict]:
    """(arrays in the ``timeseries.npz`` layout, support footsteps per agent) from an MCAP file."""
    import numpy as np

    from coop_control.rotations import yaw_of_quat_wxyz
    from coop_ros import mcap_io

    com: dict[str, list] = {'leader': [], 'follower': []}
    delta_p: list = []
    obj: list = []
    supports: dict[str, dict] = {'leader': {}, 'follower': {}}
    for topic, _, msg in mcap_io.read_messages(path, salvage=salvage):
        agent = topic.split('/')[1] if topic.count('/') >= 2 else ''
        if topic.endswith('/gait_state') and agent in com:
            t = _stamp_s(msg)
            com[agent].append((t, msg.com.x, msg.com.y, msg.com.z))
            if agent == 'follower':
                delta_p.append((t, msg.delta_p.x, msg.delta_p.y))
        elif topic.endswith('/footstep_plan') and agent in supports:
            for s in msg.steps:
                supports[agent][round(s.t_start, 3)] = (s.x, s.y, s.theta, s.foot)
        elif topic == '/object/pose':
            q = msg.pose.orientation
            yaw = yaw_of_quat_wxyz(q.w, q.x, q.y, q.z)
            obj.append((_stamp_s(msg), msg.pose.position.x, msg.pose.position.y, msg.pose.position.z, yaw))
    base = com['follower'] or com['leader']
    if not base:
        raise ValueError(f'{path}: no /leader/gait_state or /follower/gait_state messages to plot')
    t = np.array([r[0] for r in base])
    out = {'t': t, 'delta_p_follower': np.array(delta_p).reshape(-1, 3)}
    for agent, rows in com.items():
        if rows:
            a = np.array(sorted(rows))
            out[f'com_{agent}'] = np.stack([np.interp(t, a[:, 0], a[:, k]) for k in (1, 2, 3)], axis=1)
    if obj:
        a = np.array(sorted(obj))
        out['object'] = np.stack([np.interp(t, a[:, 0], a[:, k]) for k in (1, 2, 3, 4)], axis=1)
    steps = {a: np.array([v for _, v in sorted(s.items())]).reshape(-1, 4) for a, s in supports.items()}
    return out, steps


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog='plot_run.sh', description=__doc__.split('\n\n')[0])
    p.add_argument('recording', type=pathlib.Path, help='an MCAP file written by record_node / run_scenario')
    p.add_argument('--out', type=pathlib.Path, required=True, help='directory for the PNG files')
    p.add_argument('--salvage', action='store_true', help='plot the valid prefix of a damaged file')
    args = p.parse_args(argv)
    if not args.recording.is_file():
        print(f'plot_run: {args.recording}: no such file', file=sys.stderr)
        return 2
    from coop_ros.mcap_io import McapReadError

    try:
        series, steps = series_from_recording(args.recording, args.salvage)
    except (McapReadError, ValueError) as exc:
        print(f'plot_run: {exc}', file=sys.stderr)
        return 2
    sys.path.insert(0, str(ROOT))
    from plots import footsteps_figure, velocity_figure

    args.out.mkdir(parents=True, exist_ok=True)
    velocity_figure(series, args.out / 'velocity.png', title=args.recording.name)
    footsteps_figure(series, args.out / 'footsteps.png', steps=steps, title=f'{args.recording.name}: planned supports')
    print(f'plot_run: {args.out / "velocity.png"}, {args.out / "footsteps.png"} '
          f'({len(series["t"])} samples, t = {series["t"][0]:.2f} .. {series["t"][-1]:.2f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
