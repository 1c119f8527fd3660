# observer node (stvtol_control): SCFO / LESO / LESOF on the (θ, z) channels.
observer:
  ros__parameters:
    use_sim_time: true
    kind: scfo              # scfo | leso | lesof (runtime switchable)
    omega_o: 30.0           # [rad/s] bandwidth of every observer (fair-comparison protocol)
    fal_delta_pitch: 0.02   # [rad] LESOF δ_f = 10× mocap pitch noise std
    fal_delta_altitude: 0.01  # [m] LESOF δ_f = 10× mocap position noise std
    use_jacobians: true
    use_rate_state: true
    actuator_model: true    # nominal actuator lag in the model (ESMC in wind needs it)
    control_rate_hz: 200.0
    vehicle_file: ""
    lockstep: true
    odom_topic: /stvtol/odom
    odom_divisor: 1         # = mocap_emulator rate_divisor
    odom_latency_ticks: 0   # = mocap_emulator latency_ticks
    odom_wait_timeout_s: 0.2
    command_wait_timeout_s: 0.5
    odom_timeout_s: 0.1
