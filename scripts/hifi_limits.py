"""What the hi-fi drivetrain can do at best, whatever the controller: PlantHiFi driven open
loop at full H-bridge voltage.

    python scripts/hifi_limits.py [--fmu fmus/build/PlantHiFi.fmu]

A torque command beyond the stall torque puts the supply voltage on both motors, which at
every speed is the most forward torque the voltage-driven motors can give (section IV-D
motor: 110 rpm no-load, 8.5e-3 kgf m stall; docs/hifi_plant.md). Printed:

- the largest initial tilt (at rest) from which full forward voltage from t = 0 brings the
  chassis back to upright at all (bisection to 0.01 deg), and the smallest tilt it reaches
  from the paper's 30 deg: no controller recovers a tilt full voltage cannot bring back;
- the same with every effect but the DC motor off (rolling, identical motors, rigid
  frictionless gearbox), and with the ideal actuator of eq 39 (Plant's saturation) for
  comparison;
- the torque balance of the sine setpoint at its peak speed A 2 pi / T: what the ground
  damping b_w of Table I needs against what the two motors give at that speed.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

MODES = {
    "every effect on": {},
    "DC motor only": dict(slip=False, rotor_inertia=0.0, gear_coulomb=0.0, backlash=0.0,
                          motor1_scale=1.0, motor2_scale=1.0),
    "ideal actuator (Plant)": dict(slip=False, dc_motor=False, rotor_inertia=0.0,
                                   gear_coulomb=0.0, backlash=0.0, motor1_scale=1.0,
                                   motor2_scale=1.0),
}


def smallest_tilt(fmu: str, theta0: float, mode: dict, stop: float = 3.0) -> float:
    """Smallest tilt [rad] reached under full forward voltage from rest at ``theta0``
    (before it falls through to the ground, or by ``stop``); <= 0: it came upright."""
    res = simulate_fmu(fmu, stop_time=stop, output_interval=1e-3, output=["theta"],
                       start_values=dict(mode, theta0=theta0, torque_cmd=10.0,
                                         ground_contact=False))
    th = res["theta"]
    fell = np.nonzero(th > math.radians(89.0))[0]
    return float(th[: fell[0] if len(fell) else len(th)].min())


def largest_tilt(fmu: str, mode: dict) -> float:
    lo, hi = 0.0, math.radians(60.0)
    while hi - lo > math.radians(0.01):
        mid = 0.5 * (lo + hi)
        if smallest_tilt(fmu, mid, mode) <= 0.0:
            lo = mid
        else:
            hi = mid
    return lo


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", default=str(ROOT / "fmus/build/PlantHiFi.fmu"))
    args = parser.parse_args(argv)
    if not Path(args.fmu).is_file():
        from verifier.fmubuild.builder import build_fmus
        args.fmu = str(build_fmus(models=["PlantHiFi"])["PlantHiFi"])
    for name, mode in MODES.items():
        big = largest_tilt(args.fmu, mode)
        at30 = smallest_tilt(args.fmu, math.radians(30.0), mode)
        reach = "comes upright" if at30 <= 0 else f"reaches {math.degrees(at30):.2f} deg"
        print(f"{name:24s} largest tilt brought upright {math.degrees(big):6.2f} deg "
              f"(from 30 deg it {reach})", flush=True)
    from verifier.vehicle import load_vehicle
    v = load_vehicle()
    hf = v.hifi
    speed = 0.5 * 2 * math.pi / 15.0                      # sine of section II: 0.5 m, 15 s
    w = speed / v.r_w                                     # wheel (= gearbox, upright) speed
    loss = 2 * (v.gear_ratio * hf.k_e) ** 2 / hf.resistance   # both motors' back-EMF, N m s/rad
    stall = 2 * v.gear_ratio * hf.k_e * hf.supply_voltage / hf.resistance
    need = v.n_motors * v.b_w * w
    print(f"sine peak {speed:.3f} m/s = {w * 60 / (2 * math.pi):.1f} rpm: ground damping needs "
          f"{need:.3f} N m, the motors give {stall - loss * w:.3f} N m there "
          f"(stall {stall:.3f} N m); fastest steady speed "
          f"{stall / (loss + v.n_motors * v.b_w) * v.r_w:.3f} m/s with no torque left to balance")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
