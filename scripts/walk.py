#!/usr/bin/env python3
"""Headless walk of one humanoid in MuJoCo under IS-MPC + whole-body QP; writes metrics and a plot.

Patterns: stand (10 s), forward (1 m at 0.1 m/s), lateral (0.3 m), turn (45 deg),
all (stand 3 s, forward 2 m at 0.1 m/s, lateral 0.5 m, turn 90 deg, stop).
Writes OUT/walk_metrics.json (footsteps, CoM tracking, com_acc_slope / com_acc_r2 of the realised vs commanded
CoM acceleration, zmp_tracking_rmse_m of the planned vs contact ZMP) and OUT/walk.png.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys

from coop_control.agent import MPC_STATES
from coop_control.wbc import WbcParams
from coop_sim.walk_bench import PATTERNS, write_walk


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--pattern', choices=sorted(PATTERNS), default='forward')
    ap.add_argument('--out', type=pathlib.Path, required=True, help='output directory')
    ap.add_argument('--robot', default='g1')
    ap.add_argument('--hand-mass', type=float, default=0.0, help='load per hand (kg), a constant downward force')
    ap.add_argument('--duration-scale', type=float, default=1.0, help='scale every segment duration')
    ap.add_argument('--com-generator', choices=('auto', 'ismpc', 'dcm'), default='auto',
                    help='auto: IS-MPC, DCM fallback on a failed solve')
    ap.add_argument('--mpc-state', choices=MPC_STATES, default=None,
                    help="what IS-MPC starts from each tick (AgentParams.mpc_state; default: the agent's default)")
    ap.add_argument('--wbc', choices=('auto', 'default', 'lip_tracking'), default='auto',
                    help="the whole-body QP's weights: auto (those the MPC state needs, coop_control.agent."
                         "wbc_params_for), WbcParams() or WbcParams.lip_tracking()")
    args = ap.parse_args(argv)
    wbc = {'auto': None, 'default': WbcParams(), 'lip_tracking': WbcParams.lip_tracking()}[args.wbc]
    metrics = write_walk(args.out, args.pattern, args.robot, args.hand_mass, args.duration_scale, args.com_generator,
                         args.mpc_state, wbc)
    print(json.dumps(metrics, indent=2))
    return 1 if metrics['fallen'] else 0


if __name__ == '__main__':
    sys.exit(main())
