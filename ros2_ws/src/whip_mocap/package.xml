<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_mocap</name>
  <version>0.1.0</version>
  <description>A motion capture stand-in, as a lab has one: markers on chosen whip nodes seen at a camera rate, with noise, latency, dropouts and lost when they move fast, published as sensor_msgs/PointCloud2 on mocap/markers; the model (capture.py, no ROS) and its node.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
