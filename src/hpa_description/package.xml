<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_description</name>
  <version>0.1.0</version>
  <description>URDF of the 2-DoF HPA arm: a revolute pitch joint and a prismatic reach joint, named as in /hpa/joint_states, in the frame hpa_base.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>robot_state_publisher</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>hpa_core</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-yourdfpy-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
