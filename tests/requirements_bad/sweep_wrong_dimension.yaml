# expect: wrong dimension
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
sweep:
  initial_state.theta:
    from: 0 deg
    to: 30 cm  # <- error
    step: 5 deg
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
