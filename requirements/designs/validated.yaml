# The best design found for both plants (README, "High-fidelity validation plant"): the paper's
# Bryson limits with u_max raised 10^0.75-fold and the Kalman tilt intensity 10^0.25-fold, found by
#   python scripts/design_search.py --objective capability
# (and the probes around its best point, README). It passes requirements/{sine_tracking,
# initial_angle, push_recovery}.yaml on Plant and raises what PlantHiFi recovers (largest tilt,
# largest push) over the default design, but not to the paper's 30 deg and 4 N, which the
# drivetrain cannot reach (scripts/hifi_limits.py). Verify with: verify requirements/validated/
id: validated
description: >-
  u_max 0.086 N*m (0.0153 N*m x 10^0.75, near the 0.083 N*m stall torque of one section IV-D
  motor; the paper's 0.0153 is its 2 x 90 % x 8.5e-3 kgf m read as N m), the Kalman process
  noise on the tilt 1.78e-4 rad^2/s (default x 10^0.25); the other inputs as the paper's.
design:
  x_max: [1 cm, 20 deg, 1.51 cm/s, 1 rpm]
  u_max: 0.0860382 N*m
  process_noise: [1e-10 m^2/s, 1.77828e-4 rad^2/s, 1e-2 m^2/s^3, 1 rad^2/s^3]
