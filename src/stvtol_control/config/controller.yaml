# controller node (stvtol_control): ESMC (SSMC with the observer) or the PID baseline.
controller:
  ros__parameters:
    use_sim_time: true
    law: esmc               # esmc | pid (runtime switchable)
    lambda_pitch: 8.0       # [1/s]
    lambda_altitude: 3.0    # [1/s]
    switching_pitch: 4.0    # [rad/s²] K > worst-case |d_q − d̂_q|
    switching_altitude: 1.0 # [m/s²]
    boundary_pitch: 0.4     # [rad/s] ε
    boundary_altitude: 0.2  # [m/s]
    position_bandwidth: 0.647  # [rad/s] ω_x of the shared x loop (calibrated: docs/reproduction.md)
    tilt_limit_deg: 60.0
    position_prefilter_omega: 4.0
    pitch_prefilter_omega: 15.0
    lateral_omega: 8.0
    decoupling: diagonal    # ESMC inverts diag(B); full = B⁻¹ of docs/design.md §8
    actuator_model: true
    min_throttle: 0.05
    initial_setpoint: [0.0, 0.0, 0.0]
    control_rate_hz: 200.0
    vehicle_file: ""
    lockstep: true
    odom_topic: /stvtol/odom
    odom_divisor: 1
    odom_latency_ticks: 0
    odom_wait_timeout_s: 0.2
    odom_timeout_s: 0.1
