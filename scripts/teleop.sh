#!/usr/bin/env bash
# Keyboard teleoperation (teleop_twist_keyboard keys) of the leader's object velocity.
#   scripts/teleop.sh [--human | --topic T] [--speed M_S] [--turn RAD_S] [--key-timeout S] ...
# Publishes geometry_msgs/Twist on /leader/cmd_vel (--human: /human/cmd_vel, --topic: any).
# Defaults 0.1 m/s and 0.15 rad/s (object transport); all options: scripts/teleop.sh --help
# Run it in an interactive terminal. A real-time run (sim in real-time mode + leader + follower,
# driven from this keyboard) comes with the sim node; until then it drives whatever subscribes.
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
topic=/leader/cmd_vel
args=()
while [[ $# -gt 0 ]]; do
  case "$1" in
    --human) topic=/human/cmd_vel; shift ;;
    --leader) topic=/leader/cmd_vel; shift ;;
    --topic)
      if [[ $# -lt 2 || "$2" != /* ]]; then echo "teleop.sh: error: --topic needs an absolute topic name" >&2; exit 2; fi
      topic="$2"; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; echo; args+=("$1"); shift ;;
    *) args+=("$1"); shift ;;
  esac
done
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec "$ROOT/ros2_ws/install/coop_leader/lib/coop_leader/teleop_node" "${args[@]}" --ros-args -r "cmd_vel:=$topic"
