#!/usr/bin/env bash
# colcon-build ros2_ws against the venv, which is laid out like a ROS install.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=$(pwd)/.venv
export PATH="$VENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV"
cd ros2_ws
colcon --log-base log build --event-handlers console_direct- --cmake-args \
    -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF
