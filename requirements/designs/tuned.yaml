# Design inputs tuned by: verify tune requirements/sine_tracking.yaml requirements/initial_angle.yaml requirements/push_recovery.yaml --vary 'design.x_max.1=10 deg..40 deg' --vary 'design.u_max=0.008 N*m..0.03 N*m' --budget 7 --seed 1 --out requirements/designs/tuned.yaml
# Smallest normalised margin over requirements/sine_tracking.yaml, requirements/initial_angle.yaml, requirements/push_recovery.yaml:
# +0.0703 (default design) -> +0.0781 (this design), best of 4 evaluations (stopped before the budget of 7); every evaluation in tuning.json beside this file.
# Verify with: verify FILES --design THIS_FILE
id: tuned
description: 'Tuned by verify tune: smallest normalised margin +0.0781 against +0.0703 for
  the default design over requirements/sine_tracking.yaml, requirements/initial_angle.yaml,
  requirements/push_recovery.yaml.'
design:
  x_max: [1 cm, 21.4901 deg, 1.51 cm/s, 1 rpm]
  u_max: 0.0180069 N*m
