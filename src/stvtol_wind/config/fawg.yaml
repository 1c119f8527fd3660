# Fan-array wind generator running the paper's profile (0 -> 6 -> 0 m/s over 90 s).
# Run: .venv/bin/fawg --ros-args --params-file src/stvtol_wind/config/fawg.yaml
fawg:
  ros__parameters:
    lockstep: true
    rate_hz: 200.0                  # real-time mode only
    seed: 0
    status_period_ticks: 200
    profile: paper                  # built-in (paper, calm) or a YAML file path
    autostart: true
    command_rate_hz: 10.0
    module_rows: 4
    module_cols: 4
    fans_per_module_rows: 3
    fans_per_module_cols: 3
    fan_pitch: 0.10                 # [m]
    wall_center_ned: [1.5, 0.0, -1.0]   # [m]
    max_outlet_speed: 10.0          # [m/s] at duty 1
    spin_up_time_constant: 0.3      # [s]
    spread_rate: 0.11
