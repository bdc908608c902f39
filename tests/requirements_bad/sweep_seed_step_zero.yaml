# expect: sweep.seed.step: step must be positive
id: bad_example
title: Seed range with step 0
scenario:
  duration: 1 s
sweep:
  seed: {from: 1, to: 5,
         step: 0}  # <- error
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
