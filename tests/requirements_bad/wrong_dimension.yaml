# expect: wrong dimension
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: tilt
    text: stays within 10 cm of upright
    always:
      signal: plant.theta
      abs: true
      below: 10 cm  # <- error
