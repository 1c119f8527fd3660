<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stvtol_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the stvtol graph: the rosbag2/MCAP recorder (raw CDR, lockstep-safe),
    the bag player (original timing, rate, remapping, loop, /clock) and the stvtol-bag tool
    (info, repair of bags cut short by SIGKILL).</description>
  <maintainer email="stvtol@example.com">stvtol team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>stvtol_common</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- the graph runner starts these packages' nodes -->
  <exec_depend>stvtol_dynamics</exec_depend>
  <exec_depend>stvtol_wind</exec_depend>
  <exec_depend>stvtol_mocap_bridge</exec_depend>
  <exec_depend>stvtol_control</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- the foxglove node (live view): Foxglove WebSocket server -->
  <exec_depend>python3-foxglove-sdk-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
