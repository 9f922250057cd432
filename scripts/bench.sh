#!/usr/bin/env bash
# Timing bench (IS-MPC vs dense ProxSuite baseline, follower footsteps; --ros: s1 over three processes, per part).
# Arguments go to bench.py (--help).
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/bench.py" "$@"
