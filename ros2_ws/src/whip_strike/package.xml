<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_strike</name>
  <version>0.1.0</version>
  <description>A strike at any target, no ROS: the atlas of simulated strikes, the planner, the identification of the whip from what a motion capture sees, the strike loop and its log, and the in-process simulator and plant it plans and throws on.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_sim</exec_depend>
  <exec_depend>whip_search</exec_depend>
  <exec_depend>whip_mocap</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
    <!-- Python libraries with no rosdep key: pip installs them at the versions pinned
         in the repository's requirements.txt (see README, "Dependencies"). -->
    <pip_requirement>mujoco</pip_requirement>
    <pip_requirement>scipy</pip_requirement>
  </export>
</package>
