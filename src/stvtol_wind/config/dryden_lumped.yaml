# The paper's lumped (d_q, d_w) Dryden disturbance (Section 4.2 mode), per lockstep tick.
# Run: .venv/bin/dryden --ros-args --params-file src/stvtol_wind/config/dryden_lumped.yaml
# The paper's Table 1 values were lost in the text extraction: these are assumed.
dryden:
  ros__parameters:
    mode: lumped
    lockstep: true
    rate_hz: 200.0
    seed: 0
    status_period_ticks: 200
    sigma_q: 1.0      # [rad/s^2]
    length_q: 10.0    # [m]
    sigma_w: 0.5      # [m/s^2]
    length_w: 20.0    # [m]
    airspeed: 5.0     # V [m/s]; correlation times L/V = 2 s and 4 s
