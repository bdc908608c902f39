# expect: not a quantity
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: speed
    text: wheel speed
    always:
      signal: plant.gearbox_speed_rpm
      below: fast  # <- error
