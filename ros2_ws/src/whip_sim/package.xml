<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_sim</name>
  <version>0.1.0</version>
  <description>MuJoCo plant of the 4-DOF arm swinging a 25-node whip, and its ROS 2 node.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_msgs</exec_depend>
  <exec_depend>whip_description</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
    <!-- Python libraries with no rosdep key: pip installs them at the versions pinned
         in the repository's requirements.txt (see README, "Dependencies"). -->
    <pip_requirement>mujoco</pip_requirement>
  </export>
</package>
