"""Cost of the FMUs through fmpy: one plant doStep of 1 ms, and one closed-loop macro step.

Run ``python -m verifier.build.benchmark [--fmus DIR] [--steps N]``. Prints wall-clock costs;
it is a measurement, not a test (timings depend on the machine).
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave

from .builder import build_fmus

PLANT_TO_SENSORS = ("motor_angle", "motor_speed", "imu_omega", "imu_ax", "imu_az")
SENSORS_TO_CONTROLLER = ("encoder_counts", "gyro_raw", "accel_x_raw", "accel_z_raw")


class _Slave:
    def __init__(self, path: Path, name: str):
        self.md = fmpy.read_model_description(str(path))
        self.dir = fmpy.extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def _per_call(fn, n: int) -> float:
    start = time.perf_counter()
    for k in range(n):
        fn(k)
    return (time.perf_counter() - start) / n


def benchmark(fmus: dict[str, Path], steps: int = 5000, h: float = 1e-3) -> dict[str, float]:
    """Seconds per plant doStep(h) and per Gauss-Seidel macro step of plant, sensors and
    controller with their connections copied through fmpy's getters and setters."""
    plant = _Slave(fmus["Plant"], "plant")
    plant_step = _per_call(lambda k: plant.fmu.doStep(k * h, h), steps)
    plant.close()

    plant, sensors, controller = (_Slave(fmus[n], n.lower())
                                  for n in ("Plant", "Sensors", "Controller"))
    p_out = [plant.vr[n] for n in PLANT_TO_SENSORS]
    s_in = [sensors.vr[n] for n in PLANT_TO_SENSORS]
    s_out = [sensors.vr[n] for n in SENSORS_TO_CONTROLLER]
    c_in = [controller.vr[n] for n in SENSORS_TO_CONTROLLER]
    c_u, p_u = controller.vr["torque_cmd"], plant.vr["torque_cmd"]

    def macro(k):
        t = k * h
        plant.fmu.setReal([p_u], controller.fmu.getReal([c_u]))
        plant.fmu.doStep(t, h)
        sensors.fmu.setReal(s_in, plant.fmu.getReal(p_out))
        sensors.fmu.doStep(t, h)
        controller.fmu.setInteger(c_in, sensors.fmu.getInteger(s_out))
        controller.fmu.doStep(t, h)

    macro_step = _per_call(macro, steps)
    for s in (plant, sensors, controller):
        s.close()
    return {"plant_doStep": plant_step, "macro_step": macro_step}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", metavar="DIR", help="folder with built FMUs (default: build "
                        "into a temporary folder)")
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args(argv)
    tmp = None
    if args.fmus:
        fmus = {n: Path(args.fmus) / f"{n}.fmu" for n in ("Plant", "Sensors", "Controller")}
    else:
        tmp = tempfile.mkdtemp(prefix="fmu-bench-")
        fmus = build_fmus(out_dir=tmp, models=["Plant", "Sensors", "Controller"])
    try:
        r = benchmark(fmus, args.steps)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"plant doStep of 1 ms (10 RK4 sub-steps): {r['plant_doStep'] * 1e6:8.1f} us")
    print(f"3-FMU macro step (plant, sensors, controller, connections via fmpy): "
          f"{r['macro_step'] * 1e6:8.1f} us")
    print(f"real-time factor of the closed loop at 1 ms: {1e-3 / r['macro_step']:.0f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
