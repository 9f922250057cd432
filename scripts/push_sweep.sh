#!/usr/bin/env bash
# Largest lateral torso push a robot survives, carrying and walking alone, per IS-MPC mode (both directions).
#   scripts/push_sweep.sh [--scenario h1] [--agent follower|leader] [--modes reference observer] [--json FILE]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/push_sweep.py" "$@"
