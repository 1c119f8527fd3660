# Defaults of the stvtol-report CLI (stvtol-report --config src/stvtol_analysis/config/report.yaml).
stvtol_report:
  ros__parameters:
    t_start_s: 0.0      # ignore samples before this time [s] (take-off transient)
    window_s: 1.0       # sliding-window RMSE window of the disturbance estimates [s]
    output: reports/latest
