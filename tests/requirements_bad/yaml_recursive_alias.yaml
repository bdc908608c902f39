# expect: alias '*r' refers to a node that contains it
id: bad_example
title: t
source: &r [a, *r]  # <- error
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
