# expect: unknown parameter 'plant.bw' in the FMUs' modelDescription (did you mean 'plant.b_w'?)
id: bad_example
title: Malformed requirement file
source: paper §II
scenario:
  duration: 30 s
  parameters:
    plant.bw: 0.02 N*m*s/rad  # <- error
requirements:
  - id: speed
    text: wheel speed below 110 rpm
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
