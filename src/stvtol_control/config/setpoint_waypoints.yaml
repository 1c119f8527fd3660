setpoint:
  ros__parameters:
    use_sim_time: true
    kind: waypoints
    waypoint_file: src/stvtol_control/config/waypoints_example.yaml
