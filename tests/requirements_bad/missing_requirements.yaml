# expect: missing 'requirements'
id: bad_example  # <- error
title: no requirements
scenario:
  duration: 30 s
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
