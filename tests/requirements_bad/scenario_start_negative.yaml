# expect: scenario.start: start must be between 0 s and 1e+09 s, got -5 s
id: bad_example
title: Negative start
scenario:
  start: -5 s  # <- error
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
