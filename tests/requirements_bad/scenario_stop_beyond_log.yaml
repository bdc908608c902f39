# expect: scenario.duration: the run would end at 1.1e+10 s
id: bad_example
title: Stop beyond what a log stamps
scenario:
  start: 1e9 s
  step: 1000 s
  duration: 1e10 s  # <- error
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
