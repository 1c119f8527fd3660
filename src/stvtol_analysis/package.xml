<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stvtol_analysis</name>
  <version>0.1.0</version>
  <description>Offline analysis of stvtol runs: reads rosbag2/MCAP bags with rosbags (no ROS
    runtime), aligns streams by stamp, computes the docs/design.md §9 metrics and writes
    Markdown/CSV tables and PNG figures.</description>
  <maintainer email="stvtol@example.com">stvtol team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>stvtol_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
