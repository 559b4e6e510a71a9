<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_procs</name>
  <version>0.1.0</version>
  <description>Process tools of the HPA suite: the supervisor, hpa-suite, hpa-lifecycle and the benchmark floor.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hpa_core</exec_depend>
  <exec_depend>hpa_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <!-- hpa-suite starts the nodes' executables: hpa_bringup depends on them (the suite); not
       declared here, because the node packages' tests use these tools (a dependency cycle) -->
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
