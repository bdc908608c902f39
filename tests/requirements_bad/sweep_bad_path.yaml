# expect: cannot sweep
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
sweep:
  initial_state.phi: [0 deg, 5 deg]  # <- error
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
