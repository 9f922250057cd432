#!/usr/bin/env bash
# The test command: ruff, then pytest on the default suite (tests marked `slow` excluded).
#   scripts/test.sh            default suite
#   scripts/test.sh --slow     include the slow scenario runs
#   scripts/test.sh ARGS...    extra arguments go to pytest (e.g. -k admittance -x)
set -eo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
if [[ "${1:-}" == "--help" || "${1:-}" == "-h" ]]; then
  sed -n '2,5p' "$0" | sed 's/^# \{0,1\}//'; exit 0
fi
# shellcheck disable=SC1091
source scripts/env.sh

marker=(-m "not slow")
args=()
for a in "$@"; do
  if [[ "$a" == "--slow" ]]; then marker=(); else args+=("$a"); fi
done

echo "==> ruff check"
ruff check .
echo "==> pytest"
exec python -m pytest "${marker[@]}" "${args[@]}"
