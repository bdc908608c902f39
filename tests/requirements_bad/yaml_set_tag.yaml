# expect: YAML tag '!!set' is not supported
id: bad_example
title: t
source: !!set {a, b}  # <- error
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    no_event: {signal: plant.fallen}
