# expect: missing 'duration'
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:  # <- error
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
