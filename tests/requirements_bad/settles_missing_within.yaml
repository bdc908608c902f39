# expect: missing 'within'
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: settle
    text: settles upright
    settles:  # <- error
      signal: plant.theta
      target: 0 deg
      band: 2 deg
