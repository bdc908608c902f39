# yaml-language-server: $schema=../verifier/requirements/schema.json
# Section IX of the paper names the missing step: "a robustness analysis of the controller ...
# to bridge the uncertainties of the model". This file asks how likely the paper's sine
# tracking (section II) is to hold, upright and within 110 rpm (section IV-D), on the
# vehicles that the nominal design will really meet: the LQG keeps the gains designed on the
# nominal vehicle of Table I, while the plant and the sensors are drawn from the uncertainty
# below (and the noise seed changes with every sample).
#
# Uncertainty, one standard deviation unless said otherwise, and why:
# - chassis mass m_b = 0.5 kg: 5 %. A kitchen scale reads to a few grams, but battery packs,
#   cables and fasteners differ from unit to unit by tens of grams.
# - chassis inertia I_b = 0.0029 kg m^2: 10 %, truncated at -30 % / +30 %. The least certain
#   number of Table I: it comes from a CAD model or a pendulum test, not a direct reading.
# - centre-of-mass height l = 0.06 m: 5 % (3 mm), from a balance test on a knife edge; it
#   moves with the battery's position.
# - wheel radius r_w = 32 mm: uniform +-2 % (+-0.64 mm), tyre tolerance and compression under
#   the vehicle's weight.
# - wheel-ground damping b_w = 0.01 N m s/rad: log-normal, sigma 0.5 (a factor 1.65 at one
#   sigma). It depends on the floor and the tyre and is never measured directly.
# - motor torque limit 8.5e-3 kgf m per motor: truncated normal, 10 %, from -30 % to +10 %:
#   the datasheet value is at nominal voltage; a discharged battery and unit spread lower it
#   more often than they raise it.
# - gyro bias: 0.5 deg/s. The MPU6050's zero-rate offset is up to +-20 deg/s out of the box
#   (datasheet, section 6.1), so the firmware calibrates it at start-up; 0.5 deg/s is the
#   residual of a start-up average of about 1 s against the temperature drift
#   (+-0.24 deg/s/K) of a few kelvin during a run. The estimator does not model a bias.
# - accelerometer bias: 10 mg (0.01 g0), the residual after a six-position calibration (the
#   uncalibrated zero-g offset is +-50 mg on x).
#
# Required: a pass probability of at least 0.9 at 95 % confidence (two-sided Clopper-Pearson
# lower bound). With 64 samples (about 30 s on two cores, nominal run and report included)
# that passes with at most one failing sample (0/64 gives a lower bound of 0.944, 1/64 0.916,
# 2/64 0.892). Showing 0.95
# needs at least 72 samples without a failure and 0.99 at least 368:
# raise pass_probability and run 'verify FILE --samples 512'.
id: robustness_parameters
title: Sine tracking under uncertainty of the vehicle and the sensors
source: paper §IX, §II, §IV-D
description: >-
  Monte Carlo campaign over the vehicle's mass, inertia, centre-of-mass height, wheel radius,
  wheel-ground damping, motor torque limit and the gyro and accelerometer biases, with the
  controller designed on the nominal vehicle. Each sample runs the 30 s sine of section II
  (0.5 m, 15 s) with its own noise seed; the file passes when the lower 95 % confidence bound
  of the probability that a sample meets every requirement is at least 0.9.
expect: fail
reason: >-
  The nominal design meets the sine-tracking requirements on only about half of the vehicles
  drawn (35 of 64 samples, 95 % interval 0.42 to 0.67, against the 0.9 required); the
  wheel-ground damping decides it (rank correlation with the tracking margin -0.96): above
  about the paper's 0.01 N m s/rad the tracking error exceeds 10 cm, above about 0.014 N m s/rad
  the vehicle falls.
scenario:
  duration: 30 s
  step: 1 ms
  scheme: gauss-seidel
  seed: 1
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
campaign:
  samples: 64
  sampler: sobol
  seed: 9
  vary:
    vehicle.chassis.mass: {normal: {std: 5 %}}
    vehicle.chassis.inertia: {truncated-normal: {std: 10 %, low: -30 %, high: +30 %}}
    vehicle.chassis.com_distance: {normal: {std: 5 %}}
    vehicle.wheel.radius: {uniform: {low: -2 %, high: +2 %}}
    vehicle.wheel.ground_damping: {log-normal: {sigma: 0.5}}
    vehicle.actuator.max_torque_per_motor: {truncated-normal: {std: 10 %, low: -30 %, high: +10 %}}
    vehicle.gyro.bias: {normal: {mean: 0 deg/s, std: 0.5 deg/s}}
    vehicle.accelerometer.bias: {normal: {mean: 0 g0, std: 0.01 g0}}
  pass_probability: 0.9
  confidence: 0.95
  text: Probability that the nominal design meets the sine-tracking requirements on the vehicles it will meet.
  source: paper §IX
requirements:
  - id: tracking
    text: The vehicle follows the position setpoint within ±10 cm, with a time tolerance of 1 s.
    source: paper §II
    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm, lag: 1 s}
  - id: upright
    text: The vehicle remains stable (does not fall) along the entire path.
    source: paper §II
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The angular velocity at the gearbox output (the wheel relative to the chassis) does not exceed 110 rpm.
    source: paper §IV-D
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
