#!/usr/bin/env bash
# The heaviest object the carry survives (1 kg steps), closed vs open loop IS-MPC, and the joint limit that ends it.
#   scripts/heaviest_table.sh [--scenario s1] [--modes reference observer] [--start KG] [--json FILE]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/heaviest_table.py" "$@"
