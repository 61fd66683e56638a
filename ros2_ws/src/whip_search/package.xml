<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>whip_search</name>
  <version>0.1.0</version>
  <description>Scoring and searching movements, no ROS: the in-process episode and L*, the movement primitives, the optimisers (DIRECT-L, CMA-ES, CRS2-LM, BOBYQA), the search of a target and campaigns of several, their JSON-lines logs, and the pool that runs episodes side by side.</description>
  <maintainer email="maintainers@whip-project.org">Whip project maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>whip_common</exec_depend>
  <exec_depend>whip_sim</exec_depend>
  <exec_depend>whip_controller</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
    <!-- Python libraries with no rosdep key: pip installs them at the versions pinned
         in the repository's requirements.txt (see README, "Dependencies"). -->
    <pip_requirement>nlopt</pip_requirement>
    <pip_requirement>mujoco</pip_requirement>
    <pip_requirement>cma</pip_requirement>
    <pip_requirement>ray</pip_requirement>
  </export>
</package>
