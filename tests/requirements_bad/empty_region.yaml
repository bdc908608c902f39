# expect: empty region
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
requirements:
  - id: speed
    text: wheel speed band
    always:
      signal: plant.gearbox_speed_rpm
      below: 5 rpm
      above: 10 rpm  # <- error
