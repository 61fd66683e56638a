#!/usr/bin/env bash
# colcon-build ros2_ws against the venv, which is laid out like a ROS install.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=$(pwd)/.venv
export PATH="$VENV/bin:$PATH"
export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV"
# colcon's ament prefix-path extension would warn that the venv (not a colcon install) has
# no local_setup.* files; CMake finds the venv's ROS packages through the paths above.
export COLCON_EXTENSION_BLOCKLIST=colcon_core.prefix_path.ament
# colcon runs make with -j N -l N (N CPUs) unless MAKEFLAGS says otherwise; under a
# background load (.ci/run builds the image beside the set-up) -l N leaves one job at a time:
# whip_msgs took 98-106 s so and 65-75 s with -j N alone, beside four niced busy loops.
export MAKEFLAGS="${MAKEFLAGS:--j$(nproc)}"
cd ros2_ws
colcon --log-base log build --event-handlers console_direct- --cmake-args \
    -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF
