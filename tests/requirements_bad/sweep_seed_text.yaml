# expect: sweep.seed.to: 'to' of a seed range is an integer, got 'ten'
id: bad_example
title: Seed range with a text bound
scenario:
  duration: 1 s
sweep:
  seed:
    from: 1
    to: ten  # <- error
    step: 1
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
