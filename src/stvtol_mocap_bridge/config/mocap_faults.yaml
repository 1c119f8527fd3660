# mocap_emulator with faults, for robustness runs: 100 Hz, 2 ticks latency, random dropouts and
# outliers, one scheduled 0.5 s blackout (the bridge goes STALE and recovers).
mocap_emulator:
  ros__parameters:
    use_sim_time: true
    mocap_frame: enu
    control_rate_hz: 200.0
    rate_divisor: 2
    latency_ticks: 2
    position_noise_m: 0.001
    attitude_noise_rad: 0.002
    dropout_probability: 0.02
    dropout_windows_s: [5.0, 5.5]
    outlier_probability: 0.005
    outlier_times_s: [2.0, 8.0]
    outlier_magnitude_m: 0.3
    seed: 7
bridge:
  ros__parameters:
    use_sim_time: true
    expected_rate_hz: 100.0
