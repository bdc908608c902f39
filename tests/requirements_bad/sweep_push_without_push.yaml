# expect: needs a 'push' block
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
sweep:
  push.force: [1 N, 2 N]  # <- error
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
