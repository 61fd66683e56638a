<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_analysis</name>
  <version>0.1.0</version>
  <description>The paper's analyses, reports and figures, without ROS: Tables 1-2, Figures 2, 7, 8, pictures of bags and search logs.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_sim</exec_depend>
  <exec_depend>whip_controller</exec_depend>
  <exec_depend>whip_search</exec_depend>
  <exec_depend>whip_mocap</exec_depend>
  <exec_depend>whip_strike</exec_depend>
  <exec_depend>whip_bag</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
    <!-- Python libraries with no rosdep key: pip installs them at the versions pinned
         in the repository's requirements.txt (see README, "Dependencies"). MuJoCo's
         offscreen rendering also needs PyOpenGL and Debian's libosmesa6. -->
    <pip_requirement>mujoco</pip_requirement>
    <pip_requirement>imageio-ffmpeg</pip_requirement>
    <pip_requirement>scipy</pip_requirement>
  </export>
</package>
