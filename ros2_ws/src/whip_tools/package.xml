<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_tools</name>
  <version>0.1.0</version>
  <description>The whip command: episodes, searches, the node launcher (whip up), replay, reports, benchmarks.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_msgs</exec_depend>
  <exec_depend>whip_sim</exec_depend>
  <exec_depend>whip_controller</exec_depend>
  <exec_depend>whip_bag</exec_depend>
  <exec_depend>whip_search</exec_depend>
  <exec_depend>whip_strike</exec_depend>
  <exec_depend>whip_mocap</exec_depend>
  <exec_depend>whip_optimizer</exec_depend>
  <exec_depend>whip_analysis</exec_depend>
  <exec_depend>whip_bringup</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
    <!-- Python libraries with no rosdep key: pip installs them at the versions pinned
         in the repository's requirements.txt (see README, "Dependencies"). -->
    <pip_requirement>mujoco</pip_requirement>
    <pip_requirement>foxglove-sdk</pip_requirement>
  </export>
</package>
