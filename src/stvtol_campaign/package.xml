<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stvtol_campaign</name>
  <version>0.1.0</version>
  <description>Monte Carlo campaigns over the stvtol batch cores: scenario x controller x
    observer x parameter grid x seeds, vectorised shards on Dask distributed, resumable results,
    docs/design.md §9 metrics per run, and a report with confidence intervals and paired
    comparisons; optional replay of sampled runs through the ROS graph.</description>
  <maintainer email="stvtol@example.com">stvtol team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>stvtol_common</exec_depend>
  <exec_depend>stvtol_dynamics</exec_depend>
  <exec_depend>stvtol_wind</exec_depend>
  <exec_depend>stvtol_mocap_bridge</exec_depend>
  <exec_depend>stvtol_control</exec_depend>
  <exec_depend>stvtol_bringup</exec_depend>
  <exec_depend>stvtol_analysis</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-dask-distributed-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
