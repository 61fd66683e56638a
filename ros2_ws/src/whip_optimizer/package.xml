<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_optimizer</name>
  <version>0.1.0</version>
  <description>DIRECT-L search of whip-strike movements (L* objective), episode runners, the whip command and the optimiser node.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>whip_msgs</exec_depend>
  <exec_depend>whip_sim</exec_depend>
  <exec_depend>whip_controller</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
