# expect: did you mean 'plant.theta'
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: tilt
    text: small tilt
    always:
      signal: plnat.theta  # <- error
      abs: true
      below: 30 deg
