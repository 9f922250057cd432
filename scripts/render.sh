#!/usr/bin/env bash
# The video of a run from its MCAP recording alone.
#   scripts/render.sh FILE.mcap --out FILE.mp4 [--size WxH] [--scenario NAME|YAML] [--salvage]
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/render.py" "$@"
