#!/usr/bin/env bash
# Headless walk of one G1 in MuJoCo (IS-MPC + whole-body QP).
#   scripts/walk.sh --pattern {stand,forward,lateral,turn,all} --out DIR [--hand-mass KG] [--duration-scale S]
# Writes DIR/walk_metrics.json and DIR/walk.png; exit status 1 if the robot fell.
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/walk.py" "$@"
