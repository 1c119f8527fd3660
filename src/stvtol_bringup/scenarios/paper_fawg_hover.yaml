scenario: paper_fawg_hover
description: "Paper §4.3 in simulation: 90 s hover facing the fan-array wind generator (0 → 6 → 0 m/s), mocap feedback; SSMC vs PID."
duration_s: 90.0
control_rate_hz: 200.0
controller: ssmc
observer: scfo
seeds: [1, 2, 3]
nodes:
  plant:
    model: 3dof
    initial_position: [0.0, 0.0, -1.0]
    initial_attitude: trim
    wind_velocity_topics: ["/wind/fawg/velocity"]
  fawg:
    profile: paper
    wall_center_ned: [1.5, 0.0, -1.0]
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
