# bridge node (stvtol_mocap_bridge): mocap PoseStamped -> /stvtol/odom + /stvtol/mocap/status.
# Lockstep defaults (sim time from /clock); see the package README for every parameter.
bridge:
  ros__parameters:
    use_sim_time: true
    body_name: stvtol              # input topic /mocap/stvtol/pose
    pose_topic: ""                 # override of the input topic (empty: from body_name)
    mocap_frame: enu               # enu (REP-103 z-up, body FLU) | yup (Motive-style Y-up)
    lockstep: true                 # reliable QoS on the pose input
    expected_rate_hz: 200.0        # = control rate / emulator rate_divisor
    position_noise_m: 0.001        # filter R: mocap position noise std [m]
    attitude_noise_rad: 0.002      # filter R: mocap attitude noise std [rad]
    acceleration_psd: 0.3          # CV filter q [m^2/s^3]
    angular_acceleration_psd: 3.0  # attitude filter q [rad^2/s^3]
    initial_velocity_std_mps: 1.0
    initial_angular_rate_std_radps: 1.0
    max_speed_mps: 15.0            # jump gate: |dp| > max_speed*dt + jump_margin_m -> reject
    max_angular_rate_radps: 20.0   # jump gate on the rotation angle
    jump_margin_m: 0.02
    jump_margin_rad: 0.05
    quaternion_norm_tolerance: 0.01
    reset_gap_s: 0.25              # longer gap -> filter re-initialised
    stale_timeout_s: 0.1           # newest accepted sample older than this -> STALE
    status_period_s: 0.5
    pose_output: measured          # measured | filtered
    odom_topic: /stvtol/odom
    status_topic: /stvtol/mocap/status
