# Example user profile for the fawg node (parameter `profile: <path to this file>`).
# Times in seconds from the profile start, speeds in m/s (nominal outlet speed).
name: gusts
duration: 40.0
envelope:
  - {type: ramp, start: 0.0, end: 5.0, from: 0.0, to: 3.0}
  - {type: sinusoid, start: 10.0, mean: 3.0, amplitude: 1.5, period: 4.0}
  - {type: step, start: 25.0, speed: 5.0}
  - {type: ramp, start: 30.0, end: 38.0, from: 5.0, to: 0.0}
spatial: {amplitude: 0.2, cycles: 1.0, phase: 0.0}
turbulence: {intensity: 0.05, time_constant: 0.5}
