<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hpa_sweep</name>
  <version>0.1.0</version>
  <description>Parameter sweeps and Monte Carlo runs of the offline simulator on a process pool or a Dask cluster, with a results table, resume, progress and maps.</description>
  <maintainer email="hpa@example.com">hpa developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>hpa_core</exec_depend>
  <exec_depend>hpa_tools</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pip: pyarrow, dask[distributed] (pinned in requirements.txt); the progress bar is hpa_tools.progress -->
  <exec_depend>python3-pyarrow</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
