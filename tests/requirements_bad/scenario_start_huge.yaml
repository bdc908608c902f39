# expect: scenario.start: start must be between 0 s and 1e+09 s, got 1e+15 s
id: bad_example
title: Huge start
scenario:
  duration: 1 s
  start: 1e15 s  # <- error
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
