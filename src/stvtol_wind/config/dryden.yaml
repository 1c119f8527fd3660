# Physical MIL-F-8785C Dryden wind at the vehicle, answered per lockstep tick.
# Run: .venv/bin/dryden --ros-args --params-file src/stvtol_wind/config/dryden.yaml
dryden:
  ros__parameters:
    mode: velocity
    lockstep: true
    rate_hz: 200.0                  # real-time mode only
    seed: 0
    status_period_ticks: 200
    wind_speed_20ft: 5.0            # W20 [m/s]; sigma_w = 0.1*W20
    shaping: dryden                 # or first_order
    min_airspeed: 1.0               # V floor [m/s]
    mean_wind_speed: 0.0            # [m/s]
    mean_wind_from_direction: 0.0   # [rad], 0 = from north (blows along -x)
    altitude_offset: 0.0            # height of the NED origin above ground [m]
