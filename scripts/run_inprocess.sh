#!/usr/bin/env bash
# A scenario in one process without ROS (fast development loops, batches).
#   scripts/run_inprocess.sh SCENARIO [--out DIR] [--duration S] [--follower-params YAML]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/run_inprocess.py" "$@"
