# expect: different dimensions
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: track
    text: follows the setpoint
    tracks:
      signal: plant.x_t
      reference: plant.theta  # <- error
      tolerance: 10 cm
      lag: 1 s
