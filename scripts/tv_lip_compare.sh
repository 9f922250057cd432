#!/usr/bin/env bash
# The time-varying LIP from the measured vertical hand force against the nominal one, side by side per case.
#   scripts/tv_lip_compare.sh [--cases mass_up mass_down s4 human_load] [--json FILE] [--no-grasp-guard]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/tv_lip_compare.py" "$@"
