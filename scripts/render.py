"""The video of a run from its recording alone: scripts/render.sh RUN.mcap --out RUN.mp4.

Usage: scripts/render.sh FILE.mcap --out FILE.mp4 [--size WxH] [--scenario NAME|YAML] [--salvage]

Each robot's joint states and odometry (its base pose) and /object/pose, by their header stamps (sim
time), are put back into the MuJoCo model of the run's scenario (the recording carries it as its
scenario.yaml attachment; --scenario for a recording without one) and rendered as scripts/run_scenario.sh
--video does: H.264, 25 frames per second of sim time, a camera following the object, the sim time and
the leader's command (the scenario's profile, or the teleop twists the recording holds) overlaid.
"""

from __future__ import annotations

import argparse
import pathlib
import sys


def main(argv=None) -> int:
    from coop_sim.video import VIDEO_SIZE, parse_size

    p = argparse.ArgumentParser(prog='render.sh', description=__doc__.split('\n\n')[0],
                                epilog='\n\n'.join(__doc__.split('\n\n')[1:]),
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('recording', type=pathlib.Path, help='an MCAP file written by run_scenario (record_node)')
    p.add_argument('--out', type=pathlib.Path, required=True, help='the video file to write (.mp4)')
    p.add_argument('--size', default=f'{VIDEO_SIZE[0]}x{VIDEO_SIZE[1]}', metavar='WxH',
                   help='video size (default %(default)s)')
    p.add_argument('--scenario', default=None, help="the run's scenario (bundled name or YAML path) when the "
                   'recording carries none')
    p.add_argument('--salvage', action='store_true', help='render the valid prefix of a damaged file')
    args = p.parse_args(argv)
    try:
        size = parse_size(args.size)
    except ValueError as exc:
        p.error(f'--size: {exc}')
    if args.out.suffix.lower() != '.mp4':
        p.error(f'--out {args.out}: the video is an .mp4 file')
    if not args.recording.is_file():
        print(f'render: {args.recording}: no such file', file=sys.stderr)
        return 2
    from coop_ros.mcap_io import McapReadError
    from coop_sim.scenario import ScenarioError, load_scenario
    from coop_sim.video import render_recording_video

    try:
        scenario = load_scenario(args.scenario) if args.scenario else None
        stats = render_recording_video(args.recording, args.out, size, scenario, args.salvage,
                                       log=lambda text: print(f'render: {text}', file=sys.stderr, flush=True))
    except (McapReadError, ScenarioError, ValueError, OSError) as exc:
        print(f'render: {exc}', file=sys.stderr)
        return 2
    print(f'render: {stats.text()}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
