<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_bringup</name>
  <version>0.1.0</version>
  <description>Launch files, the table of the system's nodes and every node's parameters.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>whip_sim</exec_depend>
  <exec_depend>whip_controller</exec_depend>
  <exec_depend>whip_optimizer</exec_depend>
  <exec_depend>whip_mocap</exec_depend>
  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_description</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
