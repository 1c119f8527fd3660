scenario: crosswind_fawg
description: "6-DOF hover in the fan-array wind (paper profile 0 → 6 → 0 m/s, 90 s) with the wall turned off the vehicle's heading (fawg wall_azimuth_deg: 0 = head-on to the belly); mocap feedback, roll/yaw hold and lateral position loop."
duration_s: 90.0
control_rate_hz: 200.0
controller: ssmc
observer: scfo
seeds: [1]
nodes:
  plant:
    model: 6dof
    initial_position: [0.0, 0.0, -1.0]
    initial_attitude: trim
    wind_velocity_topics: ["/wind/fawg/velocity"]
  fawg:
    profile: paper
    wall_center_ned: [1.5, 0.0, -1.0]
    wall_azimuth_deg: 0.0
  mocap_emulator:
    rate_divisor: 1
    latency_ticks: 1
    position_noise_m: 0.001
    attitude_noise_rad: 0.002
  bridge: {}
  observer: {}
  controller:
    initial_setpoint: [0.0, 0.0, -1.0]
  setpoint:
    kind: hover
    position: [0.0, 0.0, -1.0]
  recorder: {}
