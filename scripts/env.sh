# Source this for a shell with the venv and the built workspace:  . scripts/env.sh
_whip_root=$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)
export PATH="$_whip_root/.venv/bin:$PATH"
export AMENT_PREFIX_PATH="$_whip_root/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
if [ -f "$_whip_root/ros2_ws/install/setup.sh" ]; then
    COLCON_CURRENT_PREFIX="$_whip_root/ros2_ws/install" . "$_whip_root/ros2_ws/install/setup.sh"
fi
# runs/ (logs, bags) under WHIP_ROOT: a caller's is kept (the image's /home/whip, a test's)
export WHIP_ROOT="${WHIP_ROOT:-$_whip_root}"
# No OpenGL backend loaded when MuJoCo is imported (0.3 s in every node and `whip` command):
# whip report --video makes its own OSMesa context (whip_analysis.video).
export MUJOCO_GL="${MUJOCO_GL:-disable}"
unset _whip_root
