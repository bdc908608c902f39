# expect: needs a Boolean signal
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: up
    text: stays upright
    no_event:
      signal: plant.theta  # <- error
