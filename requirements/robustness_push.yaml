# yaml-language-server: $schema=../verifier/requirements/schema.json
# Section VII asks the vehicle to survive a 4 N push ("the maximum stabilizable thrust force
# is about 4N", Fig 17); push_recovery.yaml checks one push at rest. Here the push comes at
# any moment of the section II sine run, from either side, with a strength and length that
# vary as a real knock does:
# - time: uniform over 2 s .. 25 s, so that every phase of the sine (standing still at a
#   turning point, full speed through the middle) is hit and 5 s remain to recover;
# - force: uniform over -4 N .. +4 N, either direction, up to the paper's 4 N;
# - duration: log-normal around the 0.1 s of push_recovery.yaml (an "impulsive" push, short
#   against the closed-loop time constants of 0.1-0.26 s), sigma 0.3: 90 % of the pushes last
#   0.06 s .. 0.16 s.
# The requirements are the ones a push must not break: stay upright, stay within 110 rpm.
# Tracking within 10 cm is not required while the vehicle catches a push.
# Required: pass probability >= 0.9 at 95 % confidence (two-sided Clopper-Pearson lower
# bound); 64 samples pass with at most one failure.
id: robustness_push
title: Pushes at random times, strengths and durations during the sine run
source: paper §VII, Fig 17, §II
description: >-
  Monte Carlo campaign over a rectangular push at the chassis centre of mass during the 30 s
  sine of section II: its time (2..25 s), force (-4..4 N) and duration (log-normal around
  0.1 s). The vehicle must stay upright and keep the gearbox output below 110 rpm; the file
  passes when the lower 95 % confidence bound of the pass probability is at least 0.9.
expect: fail
reason: >-
  Some pushes of up to 4 N during the sine run make the vehicle fall (the campaign lists
  them), too many for the lower 95 % confidence bound of the pass probability to reach the
  required 0.9.
scenario:
  duration: 30 s
  step: 1 ms
  scheme: gauss-seidel
  seed: 1
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
  push: {time: 10 s, force: 4 N, duration: 0.1 s}
campaign:
  samples: 64
  sampler: sobol
  seed: 11
  vary:
    push.time: {uniform: {low: 2 s, high: 25 s}}
    push.force: {uniform: {low: -4 N, high: 4 N}}
    push.duration: {log-normal: {median: 0.1 s, sigma: 0.3}}
  pass_probability: 0.9
  confidence: 0.95
  text: Probability that a push of up to 4 N at any moment of the sine run is survived.
  source: paper §VII
requirements:
  - id: upright
    text: The vehicle does not fall.
    source: paper §VII, Fig 17
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The angular velocity at the gearbox output (the wheel relative to the chassis) does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
