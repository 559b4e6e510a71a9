<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_analysis</name>
  <version>0.1.0</version>
  <description>HPA analysis of recorded bags: columns, hpa-report, hpa-replay-check, golden bags, Foxglove layout.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hpa_bag</exec_depend>
  <exec_depend>hpa_bag_tools</exec_depend>
  <exec_depend>hpa_core</exec_depend>
  <exec_depend>hpa_tools</exec_depend>
  <exec_depend>hpa_ros</exec_depend>
  <exec_depend>hpa_procs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-mcap</exec_depend>
  <!-- hpa-replay-check in ROS mode starts hpa-controller and hpa-play -->
  <exec_depend>hpa_controller_node</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
