scenario: paper_observers
description: "Paper §4.2: sine X target, lumped Dryden pitch/vertical disturbance, the same ESMC fed by SCFO, LESOF or LESO."
duration_s: 20.0
control_rate_hz: 200.0
controller: ssmc
observer: scfo
seeds: [1, 2, 3]
nodes:
  plant:
    model: 3dof
    initial_position: [0.0, 0.0, 0.0]
    initial_attitude: upright
    wind_lumped_topics: ["/wind/dryden/lumped"]
  dryden:
    mode: lumped
    # Calibrated on the LESO baseline, seeds 1–10 (stvtol-calibrate dryden; docs/reproduction.md §3)
    sigma_q: 5.223    # [rad/s^2]
    length_q: 20.0    # [m] = L_w (one turbulence scale for both channels)
    sigma_w: 1.359    # [m/s^2]
    length_w: 20.0    # [m]
  mocap_emulator:
    rate_divisor: 1
    latency_ticks: 1
  bridge: {}
  observer: {}
  controller:
    initial_setpoint: [0.0, 0.0, 0.0]
  setpoint:
    kind: sine
    position: [0.0, 0.0, 0.0]
    sine_axis: x
    sine_amplitude_m: 1.0
    sine_period_s: 10.0
  recorder: {}
