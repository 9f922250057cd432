#!/usr/bin/env bash
# Record ROS 2 topics to an MCAP file (ros2 profile, zstd chunks); Ctrl-C / SIGTERM finalises it.
#   scripts/record.sh OUT.mcap [--topics T ...] [--duration S] [--clock auto|sim|wall] [--force]
# Default: every topic (discovered from the graph), log times from /clock when a sim runs.
# Exit status 2 on bad arguments. All options: scripts/record.sh --help
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
usage() { sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; }
if [[ $# -eq 0 ]]; then usage >&2; echo "record.sh: error: OUT.mcap is required" >&2; exit 2; fi
if [[ "$1" != -* && "$1" != *.mcap ]]; then
  echo "record.sh: error: output must end in .mcap, got '$1'" >&2; exit 2
fi
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec "$ROOT/ros2_ws/install/coop_sim/lib/coop_sim/record_node" "$@"
