<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_optimizer</name>
  <version>0.1.0</version>
  <description>The optimiser node: its optimise, campaign and strike action servers and optimise service, thin shells over whip_search and whip_strike, and the episodes it runs over the plant and controller nodes (or in-process).</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_msgs</exec_depend>
  <exec_depend>whip_search</exec_depend>
  <exec_depend>whip_strike</exec_depend>
  <exec_depend>whip_mocap</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>whip_bag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
