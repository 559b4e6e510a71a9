<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_bag_tools</name>
  <version>0.1.0</version>
  <description>ROS 2 command-line tools for rosbag2-compatible MCAP bags: hpa-record, hpa-play, hpa-recover.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hpa_bag</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-mcap</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>std_msgs</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
