# controller node with the PID baseline (gains from the ESMC gains by the matching rule).
controller:
  ros__parameters:
    use_sim_time: true
    law: pid
    lambda_pitch: 8.0
    lambda_altitude: 3.0
    switching_pitch: 4.0
    switching_altitude: 1.0
    boundary_pitch: 0.4
    boundary_altitude: 0.2
