#!/usr/bin/env bash
# Run a scenario headless (sim, leader, follower as separate processes). --help for options.
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/run_scenario.py" "$@"
