# Paper §4.2 over seeds and LESOF's δ (docs/design.md §10: report LESOF across δ): the same ESMC
# fed by SCFO, LESO and LESOF, sine X target in lumped Dryden, 20 s, seeds 1–20.
campaign: observers_delta
description: "paper_observers: SCFO vs LESO vs LESOF across LESOF delta, 20 seeds"
scenarios: [paper_observers]
controllers: [ssmc]
observers: [scfo, leso, lesof]
grid:
  lesof_delta: [0.005, 0.01, 0.02]
seeds: {start: 1, count: 20}
shard_size: 20
report:
  metrics: [track_theta, track_Z, est_theta, est_Z, est_d_q, est_d_w]
