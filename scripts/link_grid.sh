#!/usr/bin/env bash
# One agent's link over a grid of latency x loss (link_grid.json, link_grid.md). --help for options.
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/link_grid.py" "$@"
