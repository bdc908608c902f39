# expect: sweep.push.time.1: sweep point push.time = 5 s: the push at 5 s is outside the run
id: bad_example
title: Only the middle point of the sweep is invalid
scenario:
  duration: 2 s
  push: {time: 1 s, force: 4 N, duration: 0.1 s}
sweep:
  push.time:
    - 0.5 s
    - 5 s  # <- error
    - 0.8 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
