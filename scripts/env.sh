# Source me: puts the .venv (ROS 2 Jazzy from PyPI) and the built workspace on the
# environment, with DDS kept on this machine unless the caller chose otherwise.
#   source scripts/env.sh            # venv + install/ (run_suite, inspect, sweep... on PATH)
#   source /path/to/clutch-hil/scripts/env.sh   # the same from any directory
#   source scripts/env.sh --no-install  # venv only (for building)
_clutch_top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# the activate and colcon scripts read unset variables: never under `set -u`
case $- in *u*) _clutch_nounset=1; set +u ;; *) _clutch_nounset= ;; esac
# shellcheck disable=SC1091
source "$_clutch_top/.venv/bin/activate"
export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export LD_LIBRARY_PATH="$VIRTUAL_ENV/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
mkdir -p "$_clutch_top/log"
if [[ "${1:-}" != "--no-install" && -f "$_clutch_top/install/setup.bash" ]]; then
  # shellcheck disable=SC1091
  source "$_clutch_top/install/setup.bash"
  # the PyPI path's stand-ins for `ros2 launch` / `ros2 bag` (run_suite, sweep, resimulate,
  # inspect, ...) by name, from any directory, as the README writes them
  export PATH="$_clutch_top/install/clutch_bringup/lib/clutch_bringup:$_clutch_top/install/clutch_bag/lib/clutch_bag:$PATH"
fi
if [[ -n "$_clutch_nounset" ]]; then set -u; fi
unset _clutch_top _clutch_nounset
