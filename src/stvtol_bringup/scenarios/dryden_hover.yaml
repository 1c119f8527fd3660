scenario: dryden_hover
description: "Hover in physical MIL-F-8785C Dryden turbulence on a 3 m/s mean wind from the north, mocap feedback; every observer/controller pair."
duration_s: 30.0
control_rate_hz: 200.0
controller: ssmc
observer: scfo
seeds: [1, 2, 3]
nodes:
  plant:
    model: 3dof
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
