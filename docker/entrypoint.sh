#!/bin/bash
# Source ROS 2 Jazzy, the pip-only dependencies' venv and the built workspace, then run
# the command (default: a shell).
set -e
source /opt/ros/jazzy/setup.bash
source /opt/whip/venv/bin/activate
source /opt/whip/ros2_ws/install/setup.bash
export PATH="/opt/whip/ros2_ws/install/whip_tools/lib/whip_tools:$PATH"   # `whip`
exec "$@"
