# expect: YAML tag '!foo' is not supported
id: bad_example
title: !foo text  # <- error
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
