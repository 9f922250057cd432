#!/usr/bin/env bash
# One-command setup: creates .venv, installs the pinned dependencies, fixes the ROS wheels'
# CMake paths and builds the colcon workspace. Idempotent: a second run on a ready tree only
# checks and finishes in seconds.
#
# Usage: scripts/setup.sh [--clean]     (--clean removes .venv and the workspace build first)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.venv"
WS="$ROOT/ros2_ws"
PY="${PYTHON:-python3}"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

step() { printf '\n==> %s\n' "$*"; }
fail() { printf '\nsetup.sh: FAILED: %s\n' "$*" >&2; exit 1; }
trap 'fail "command on line $LINENO exited with $?"' ERR

if [[ "${1:-}" == "--help" || "${1:-}" == "-h" ]]; then
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0
fi
if [[ "${1:-}" == "--clean" ]]; then
  step "removing .venv and ros2_ws/{build,install,log}"
  rm -rf "$VENV" "$WS/build" "$WS/install" "$WS/log"
fi

start=$(date +%s)

step "python: $($PY --version 2>&1)"
"$PY" -c 'import sys; assert sys.version_info >= (3, 10), sys.version' \
  || fail "Python >= 3.10 is required (found $($PY --version 2>&1))"

if [[ ! -x "$VENV/bin/python" ]]; then
  step "creating virtual environment $VENV"
  "$PY" -m venv "$VENV" || fail "could not create $VENV (is python3-venv installed?)"
fi

REQ_HASH="$(sha256sum "$ROOT/requirements.txt" | cut -d' ' -f1)"
STAMP="$VENV/.requirements.sha256"
if [[ "$(cat "$STAMP" 2>/dev/null || true)" != "$REQ_HASH" ]]; then
  step "installing pinned dependencies from requirements.txt (about a minute on a cold cache)"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$ROOT/requirements.txt" \
    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2) \
    || fail "pip install -r requirements.txt"
  echo "$REQ_HASH" > "$STAMP"
else
  step "dependencies up to date (requirements.txt unchanged)"
fi

step "checking imports"
"$VENV/bin/python" - <<'PYEOF' || fail "a dependency does not import (see the traceback above)"
import casadi, mcap, mujoco, numpy, pinocchio, proxsuite, rclpy, yaml  # noqa: F401
print(f"  mujoco {mujoco.__version__}, pinocchio {pinocchio.__version__}, numpy {numpy.__version__}")
PYEOF

step "fixing the CMake paths hard-coded in the ROS wheels"
"$VENV/bin/python" "$ROOT/scripts/fix_wheel_cmake_paths.py" "$VENV" || fail "fix_wheel_cmake_paths.py"

step "building the workspace with colcon"
mkdir -p "$WS/log"
(
  cd "$WS"
  export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV"
  export PATH="$VENV/bin:$PATH"
  "$VENV/bin/colcon" --log-base "$WS/log" build --symlink-install \
    --event-handlers console_cohesion- status- summary+ \
    --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF \
    > "$WS/log/colcon-build.out" 2>&1 \
    || { tail -n 60 "$WS/log/colcon-build.out" >&2; exit 1; }
  grep -E "Summary|finished|failed" "$WS/log/colcon-build.out" || true
) || fail "colcon build (full log: ros2_ws/log/colcon-build.out)"

step "done in $(( $(date +%s) - start )) s. For a ready shell: source scripts/env.sh"
