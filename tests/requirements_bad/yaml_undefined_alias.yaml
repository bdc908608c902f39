# expect: found undefined alias
id: bad_example
title: *nothing  # <- error
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
