#!/usr/bin/env bash
# The leader that paces its task by what it feels of the follower, on against off, in process.
#   scripts/leader_feel_compare.sh [--cases blocked crash lag s1 s2 s3 s4] [--out DIR]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/leader_feel_compare.py" "$@"
