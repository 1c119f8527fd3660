# mocap_emulator node (stvtol_mocap_bridge): /stvtol/ground_truth/odom -> /mocap/<body>/pose.
# A clean 200 Hz mocap with 1 mm / 2 mrad noise and one tick of latency; see the README.
mocap_emulator:
  ros__parameters:
    use_sim_time: true
    body_name: stvtol
    pose_topic: ""
    mocap_frame: enu               # enu | yup
    frame_id: world
    lockstep: true
    control_rate_hz: 200.0         # the plant's tick rate
    rate_divisor: 1                # mocap rate = 200 / 1 Hz
    latency_ticks: 1               # at tick k publish the capture of tick k-1
    position_noise_m: 0.001
    attitude_noise_rad: 0.002
    dropout_probability: 0.0
    # dropout_windows_s: [5.0, 5.5]   # scheduled blackouts, pairs [start, end, ...] [s]
    outlier_probability: 0.0
    # outlier_times_s: [2.0, 8.0]    # scheduled outliers [s]
    outlier_magnitude_m: 0.3
    seed: 0
