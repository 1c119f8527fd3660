<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>stvtol_control</name>
  <version>0.1.0</version>
  <description>Disturbance observers (SCFO, LESO, LESOF), controllers (ESMC, cascaded PID),
    horizontal position loop, roll/yaw PID, control allocation and setpoint generation for the
    ST-VTOL, as ROS-free batch-ready cores and thin rclpy nodes.</description>
  <maintainer email="stvtol@example.com">stvtol team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>stvtol_common</exec_depend>
  <exec_depend>stvtol_dynamics</exec_depend>
  <exec_depend>stvtol_wind</exec_depend>
  <exec_depend>stvtol_mocap_bridge</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-control-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
