#!/usr/bin/env bash
# Every bundled scenario, one after the other, and DIR/report.md (one row each, figures linked).
#   scripts/run_all_scenarios.sh --out DIR [--inprocess] [--only s2,s4] [--no-snapshots]   (--help for more)
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/run_all_scenarios.py" "$@"
