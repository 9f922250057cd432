"""The figures of a run from its recording alone (no sim output needed).

Usage: scripts/plot_run.sh FILE.mcap --out DIR [--salvage]

Reads ``/leader/gait_state``, ``/follower/gait_state`` (CoM, delta_p), ``/object/pose`` and the
``footstep_plan`` topics, by their header stamps (sim time), and a teleop's ``/leader/cmd_vel`` or
``/human/cmd_vel``, and writes DIR/velocity.png (the paper's Fig. 5 in the object frame, against the
recorded commanded twists when there are any) and DIR/footsteps.png (every planned support footstep of
each agent, and the object's path).
"""

from __future__ import annotations

import argparse
import pathlib
import sys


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
    from coop_sim.recording_plots import recording_figures, series_from_recording

    try:
        series, steps = series_from_recording(args.recording, args.salvage)
    except (McapReadError, ValueError) as exc:
        print(f'plot_run: {exc}', file=sys.stderr)
        return 2
    recording_figures(series, steps, args.out, args.recording.name)
    print(f'plot_run: {args.out / "velocity.png"}, {args.out / "footsteps.png"} '
          f'({len(series["t"])} samples, t = {series["t"][0]:.2f} .. {series["t"][-1]:.2f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
