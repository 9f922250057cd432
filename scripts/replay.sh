#!/usr/bin/env bash
# Replay an MCAP recording with its original timing and a /clock.
#   scripts/replay.sh FILE.mcap [--rate R] [--loop] [--topics T ...] [--salvage]
# A truncated/corrupted file is an error naming the byte offset (exit 2); --salvage replays the
# valid prefix. Exit status 2 on bad arguments or a missing file. All options: scripts/replay.sh --help
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; }
if [[ $# -eq 0 ]]; then usage >&2; echo "replay.sh: error: FILE is required" >&2; exit 2; fi
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec "$ROOT/ros2_ws/install/coop_sim/lib/coop_sim/replay_node" "$@"
