# Source this file (bash): the project venv, the colcon install of hand_grip_msgs, the config dir.
#   source scripts/env.sh
_hg_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$_hg_root/.venv/bin/activate"
export CMAKE_PREFIX_PATH="$_hg_root/.venv${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
export AMENT_PREFIX_PATH="$_hg_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# colcon-bash's setup.bash finds its own prefix, wherever the checkout lives
source "$_hg_root/install/setup.bash"
export HAND_GRIP_CONFIG_DIR="${HAND_GRIP_CONFIG_DIR:-$_hg_root/config}"
unset _hg_root
