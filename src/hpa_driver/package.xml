<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_driver</name>
  <version>0.1.0</version>
  <description>Hardware driver template: a lifecycle node that speaks the plant's contract and reaches the rig only through one adapter class (the simulated rig, a rig behind UDP, or a lab's own).</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hpa_core</exec_depend>
  <exec_depend>hpa_ros</exec_depend>
  <!-- driver.adapter udp loads hpa_udp.adapter at run time (import by name) -->
  <exec_depend>hpa_udp</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>hpa_analysis</test_depend>
  <test_depend>hpa_bag</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
