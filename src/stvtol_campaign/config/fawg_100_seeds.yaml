# The study's FAWG claim over many seeds: paper_fawg_hover (90 s, 0 → 6 → 0 m/s, mocap
# feedback), SSMC (SCFO + ESMC) vs PID on common seeds 1–100.
campaign: fawg_100_seeds
description: "paper_fawg_hover, SSMC vs PID, 100 common seeds"
scenarios: [paper_fawg_hover]
controllers: [ssmc, pid]
observers: [scfo]
seeds: {start: 1, count: 100}
shard_size: 50
report:
  metrics: [hover_total, hover_rmse, hover_max, track_theta, track_Z, est_d_q, est_d_w]
replay: {runs: 2, duration_s: 4.0}
