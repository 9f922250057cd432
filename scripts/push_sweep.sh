#!/usr/bin/env bash
# Largest lateral torso push the carrying follower survives, per IS-MPC mode.
#   scripts/push_sweep.sh [--scenario h1] [--modes reference observer] [--json FILE]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/push_sweep.py" "$@"
