#!/usr/bin/env bash
# The figures of a run from its MCAP recording alone.
#   scripts/plot_run.sh FILE.mcap --out DIR [--salvage]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/plot_run.py" "$@"
