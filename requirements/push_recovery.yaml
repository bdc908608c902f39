# Section VII, Fig 17 of the paper: "The maximum stabilizable thrust force is about 4N",
# for "impulsive thrust forces on the vehicle center of mass".
#
# Pulse duration: 0.5 s. The paper does not state the duration of the Fig 17 pulses; every
# push it does state is "10 N ... for 0.5 s" (Fig 8, §IV-B; Fig 10, §V-B), so the same
# rectangular 0.5 s pulse is used here and only its force is varied. (A shorter pulse
# carries less impulse per newton, so it would allow a larger force: the 4 N figure is only
# comparable for the duration it was obtained with.)
id: push_recovery
title: Recovery from a push at the centre of mass
source: paper §VII, Fig 17
description: >-
  The vehicle stands at rest with the LQG controller (sensor models and noise included) and
  a zero position setpoint; at t = 1 s a horizontal force pulse of 0.5 s acts at the chassis
  centre of mass. The vehicle must not fall, bring the tilt back inside ±2° within 4 s of the
  push and keep it there, and keep the wheel speed within 110 rpm. The search finds the
  largest force it survives and compares it with the paper's 4 N.
scenario:
  duration: 10 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 1 s, force: 4 N, duration: 0.5 s}
sweep:
  push.force: [1 N, 2 N, 3 N, 4 N]
search:
  parameter: push.force
  from: 0 N
  to: 20 N
  resolution: 0.1 N
  minimum: 4 N
  text: Largest push (0.5 s pulse at the centre of mass) the vehicle recovers from.
  source: paper §VII, Fig 17
requirements:
  - id: upright
    text: The vehicle does not fall.
    source: paper §VII, Fig 17
    no_event: {signal: plant.fallen}
  - id: tilt-settles
    text: After the push the tilt returns inside ±2° within 4 s and stays there.
    source: paper §VII, Fig 17
    settles: {signal: plant.theta, target: 0 deg, band: 2 deg, within: 4 s, from: 1.5 s}
  - id: wheel-speed
    text: The angular velocity at the gearbox output does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.wheel_speed_rpm, abs: true, below: 110 rpm}
