<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_bringup</name>
  <version>0.1.0</version>
  <description>Launch file of the HPA node suite for full ROS 2 installs: the same suite as scripts/run_suite.sh.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>hpa_core</exec_depend>
  <exec_depend>hpa_description</exec_depend>
  <exec_depend>hpa_plant_node</exec_depend>
  <exec_depend>hpa_controller_node</exec_depend>
  <exec_depend>hpa_guidance_node</exec_depend>
  <exec_depend>hpa_bag_tools</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>hpa_analysis</test_depend>
  <test_depend>hpa_bag</test_depend>
  <test_depend>hpa_ros</test_depend>
  <test_depend>hpa_procs</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>rcl_interfaces</test_depend>
  <test_depend>rclpy</test_depend>
  <test_depend>rosgraph_msgs</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>visualization_msgs</test_depend>
  <!-- tests/nodes/test_colcon.py builds the workspace -->
  <test_depend>python3-colcon-common-extensions</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
