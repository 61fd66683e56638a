# Every rosdep key the workspace's package.xml files name, with what it resolves to on
# Ubuntu 24.04 (noble, ROS 2 Jazzy) and where that was read. tests/test_deployment.py checks
# that every key a package.xml names is here (or is a package of this workspace).
#
# Python keys: ros/rosdistro rosdep/python.yaml (read through the project's search tool,
# 2026-12-14), `ubuntu:` entries without a noble override.
python:
  python3-numpy: python3-numpy
  python3-matplotlib: python3-matplotlib
  python3-yaml: python3-yaml
  python3-pytest: python3-pytest
# ROS packages: released into Jazzy (ros/rosdistro jazzy/distribution.yaml); rosdep resolves
# a released package to its binary, ros-jazzy-<name with "-" for "_">, which the ros:jazzy
# image's apt sources provide.
ros:
  - action_msgs
  - ament_flake8
  - ament_pep257
  - ament_index_python
  - builtin_interfaces
  - diagnostic_msgs
  - geometry_msgs
  - launch
  - launch_ros
  - lifecycle_msgs
  - rcl_interfaces
  - rclpy
  - robot_state_publisher
  - rosgraph_msgs
  - sensor_msgs
  - std_msgs
  - visualization_msgs
  - ament_cmake
  - rosidl_default_generators
  - rosidl_default_runtime
# No rosdep key gives these at the versions the results depend on (python3-nlopt exists,
# but noble ships NLopt 2.7, and Table 1 is reproduced bit for bit with 2.11): pip installs
# them from requirements.txt's pins, in a venv (see docker/Dockerfile). Each package names
# its own as <pip_requirement> in package.xml. scipy too (the atlas's Sobol points and the
# whip's identification are reproduced with its pinned release), and ray (no key).
pip: [mujoco, nlopt, cma, rosbags, mcap, scipy, ray]
