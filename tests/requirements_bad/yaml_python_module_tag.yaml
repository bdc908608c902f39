# expect: YAML tag '!!python/module:os' is not supported
id: bad_example
title: !!python/module:os  # <- error
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
