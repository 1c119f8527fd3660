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
    # loop shaping of both laws (docs/design.md §8; docs/envelope.md: the margins they buy)
    actuator_lead_time: 0.01     # [s] τ_f the modelled actuators are led to; 0 = off
    thrust_feedforward: true     # shared x loop tilts against the throttle's horizontal push
    integral_ratio: 0.15         # PID: integral pole r_i·λ
    disturbance_ratio: 0.25      # ESMC: d̂'s external part low-passed at r_d·λ (0 = raw)
    esmc_pitch_rate: measured    # measured (gyro) | estimate (q̂, the study's law)
    pid_vertical_rate: observer  # observer (ŵ) | odometry (the bridge's w)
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
