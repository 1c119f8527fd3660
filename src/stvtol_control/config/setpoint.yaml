# setpoint node (stvtol_control): the paper's sine tracking target on z.
setpoint:
  ros__parameters:
    use_sim_time: true
    kind: sine              # hover | step | sine | waypoints
    position: [0.0, 0.0, 0.0]
    sine_axis: z
    sine_amplitude_m: 0.5
    sine_period_s: 10.0
    lockstep: true
