# expect: outside the search range
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
search:
  parameter: initial_state.theta
  from: 0 deg
  to: 20 deg
  resolution: 0.5 deg
  minimum: 30 deg  # <- error
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
