#!/usr/bin/env bash
# Monte Carlo evaluation over random scenarios (summary.json, summary.md).
#   scripts/monte_carlo.sh --runs N --out DIR [--seed S] [--ros] [--duration S] [--workers N | --scheduler ADDR]
#   scripts/monte_carlo.sh --resume DIR
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/monte_carlo.py" "$@"
