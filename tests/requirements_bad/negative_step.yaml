# expect: step must be positive
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  step: -1 ms  # <- error
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
