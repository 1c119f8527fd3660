# Waypoint list for the setpoint node (kind: waypoints). NED metres, t in seconds.
# Not a ROS parameter file: loaded by stvtol_control.setpoints.load_waypoints.
interpolation: linear
waypoints:
  - {t: 0.0, x: 0.0, y: 0.0, z: 0.0}
  - {t: 5.0, x: 0.0, y: 0.0, z: -1.0}
  - {t: 10.0, x: 1.0, y: 0.0, z: -1.0}
  - {t: 15.0, x: 0.0, y: 0.0, z: 0.0}
