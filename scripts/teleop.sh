#!/usr/bin/env bash
# Drive a real-time run from the keyboard (teleop_twist_keyboard keys).
#   scripts/teleop.sh [leader|human] [--scenario S] [--out DIR] [--duration S] [--no-sim] [teleop options]
#   leader: sim + leader robot (task from /leader/cmd_vel) + follower; scenario default s1
#   human:  sim with a human's compliant hands (/human/cmd_vel) + follower; scenario default h1
#   --no-sim: only the keyboard node (publish to a run started elsewhere, same ROS_DOMAIN_ID)
# The run's files (metrics.json, run.mcap, velocity.png, logs) go to --out (default /tmp/coop_teleop_<pid>).
# Teleop options (--speed M_S, --turn RAD_S, --key-timeout S, ...): scripts/teleop.sh --help-keys
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
mode=leader; scenario=""; out="/tmp/coop_teleop_$$"; duration=3600; sim=1; args=(); topic_override=
usage() { sed -n '2,8p' "$0" | sed 's/^# \{0,1\}//'; }
while [[ $# -gt 0 ]]; do
  case "$1" in
    leader|human) mode="$1"; shift ;;
    --human) mode=human; shift ;;
    --leader) mode=leader; shift ;;
    --scenario|--out|--duration)
      if [[ $# -lt 2 ]]; then echo "teleop.sh: error: $1 needs a value" >&2; exit 2; fi
      case "$1" in --scenario) scenario="$2" ;; --out) out="$2" ;; --duration) duration="$2" ;; esac
      shift 2 ;;
    --no-sim) sim=0; shift ;;
    --topic)
      if [[ $# -lt 2 || "$2" != /* ]]; then echo "teleop.sh: error: --topic needs an absolute topic name" >&2; exit 2; fi
      topic_override="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    --help-keys) args+=(--help); shift ;;
    *) args+=("$1"); shift ;;
  esac
done
if ! [[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]]; then echo "teleop.sh: error: --duration must be seconds" >&2; exit 2; fi
topic=/leader/cmd_vel; [[ "$mode" == human ]] && topic=/human/cmd_vel
[[ -n "${topic_override:-}" ]] && topic="$topic_override"
[[ -z "$scenario" ]] && { [[ "$mode" == human ]] && scenario=h1 || scenario=s1; }
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
node="$ROOT/ros2_ws/install/coop_leader/lib/coop_leader/teleop_node"
teleop=("$node" "${args[@]}" --ros-args -r "cmd_vel:=$topic")
if [[ $sim == 0 || " ${args[*]} " == *" --help "* ]]; then exec "${teleop[@]}"; fi
# the status line reads the run's metrics.json once the sim stops: how it ended
teleop=("$node" "${args[@]}" --run-metrics "$out/metrics.json" --ros-args -r "cmd_vel:=$topic")
"$node" "${args[@]}" --check || exit $?      # bad options or no terminal: say so before starting a run
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-$((101 + $$ % 100))}" ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
run=(python "$ROOT/scripts/run_scenario.py" "$scenario" --out "$out" --realtime --duration "$duration"
     --domain-id "$ROS_DOMAIN_ID")
[[ "$mode" == leader ]] && run+=(--task-topic)
mkdir -p "$out"
"${run[@]}" > "$out/run_scenario.log" 2>&1 &
run_pid=$!
# a background job of a script ignores SIGINT: stop the run with SIGTERM (run_scenario stops every process)
trap 'kill -TERM $run_pid 2>/dev/null; wait $run_pid 2>/dev/null || true' EXIT
echo "teleop.sh: $mode run of $scenario in real time (domain $ROS_DOMAIN_ID), files in $out; keys drive $topic" >&2
"${teleop[@]}"
