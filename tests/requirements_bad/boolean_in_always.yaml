# expect: use 'no_event'
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: up
    text: stays upright
    always:
      signal: plant.fallen  # <- error
      below: 1 rad
