# Source this file for a ready shell:   source scripts/env.sh
# Activates .venv, overlays the colcon workspace and keeps ROS discovery on this machine.
_coop_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
if [[ ! -f "$_coop_root/ros2_ws/install/local_setup.bash" ]]; then
  echo "env.sh: the workspace is not built; run scripts/setup.sh first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_coop_root/.venv/bin/activate"
export AMENT_PREFIX_PATH="$_coop_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# shellcheck disable=SC1091
source "$_coop_root/ros2_ws/install/local_setup.bash"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# Several Python processes share few cores: one BLAS/OpenMP thread each.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export COOP_ROOT="$_coop_root"
unset _coop_root
