# Robustness sweep: observer bandwidth, model mismatch and mocap quality in the FAWG hover
# (30 s of the profile's ramp up), SSMC vs PID, 10 seeds per cell.
campaign: robustness
description: "paper_fawg_hover 30 s: omega_o, mass mismatch, mocap noise/latency"
scenarios: [paper_fawg_hover]
duration_s: 30.0
controllers: [ssmc, pid]
observers: [scfo]
grid:
  omega_o: [15, 20, 30]
  mass_mismatch_pct: [-10, 0, 10]
  mocap_latency_ticks: [1, 3]
seeds: {start: 1, count: 10}
shard_size: 10
report:
  metrics: [hover_total, hover_rmse, hover_max, track_theta]
