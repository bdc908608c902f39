# expect: YAML tag '!!python/name:os.system' is not supported
id: bad_example
title: t
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
    source: !!python/name:os.system ''  # <- error
