<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_core</name>
  <version>0.1.0</version>
  <description>ROS-free HPA physics, hydraulics, controllers, guidance and the offline simulator.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <!-- config_dir(): the installed share/hpa_core/config through the ament index -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- hpa_core.plant_kernel: the compiled plant (cached on disk) -->
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-scipy</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
