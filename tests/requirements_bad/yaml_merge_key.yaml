# expect: the merge key '<<' is not supported
id: bad_example
title: t
scenario:
  <<: {duration: 1 s}  # <- error
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
