scenario: crosswind_dryden
description: "6-DOF hover in physical Dryden turbulence on a 3 m/s mean wind from off the heading (dryden mean_wind_from_direction [rad]: 0 = head-on to the belly); mocap feedback, roll/yaw hold and lateral position loop."
duration_s: 30.0
control_rate_hz: 200.0
controller: ssmc
observer: scfo
seeds: [1]
nodes:
  plant:
    model: 6dof
    initial_position: [0.0, 0.0, -1.0]
    wind_velocity_topics: ["/wind/dryden/velocity"]
  dryden:
    mode: velocity
    wind_speed_20ft: 3.0
    mean_wind_speed: 3.0
    mean_wind_from_direction: 0.0
    altitude_offset: 1.0
  mocap_emulator:
    rate_divisor: 1
    latency_ticks: 1
  bridge: {}
  observer: {}
  controller:
    initial_setpoint: [0.0, 0.0, -1.0]
  setpoint:
    kind: hover
    position: [0.0, 0.0, -1.0]
  recorder: {}
