<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_driver_check</name>
  <version>0.1.0</version>
  <description>Conformance checker for HPA drivers (hpa-driver-check): message types, names, rate and jitter, stamps and clock, units, lifecycle, zero flow, flow direction, watchdog and the single command source, against whatever provides the plant topics.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hpa_core</exec_depend>
  <exec_depend>hpa_ros</exec_depend>
  <exec_depend>hpa_procs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>hpa_plant_node</test_depend>
  <test_depend>hpa_driver</test_depend>
  <test_depend>hpa_udp</test_depend>
  <test_depend>python3-numpy</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
