"""Cost of the FMUs through fmpy: one plant doStep of 1 ms (Plant, and PlantHiFi with every
effect on), and one closed-loop macro step.

Run ``python -m verifier.fmubuild.benchmark [--fmus DIR] [--steps N]``. Prints wall-clock costs;
it is a measurement, not a test (timings depend on the machine).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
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


ROUNDS = 5


def _per_call(fn, n: int) -> float:
    """CPU seconds per call of ``fn`` (process time: other load on the machine is not
    counted)."""
    start = time.process_time()
    for k in range(n):
        fn(k)
    return (time.process_time() - start) / n


def benchmark(fmus: dict[str, Path], steps: int = 5000, h: float = 1e-3) -> dict[str, float]:
    """Seconds per plant doStep(h) and per Gauss-Seidel macro step of plant, sensors and
    controller with their connections copied through fmpy's getters and setters."""
    # Plant and PlantHiFi (every effect on: its defaults) stand upright at rest, the same
    # work for both; CPU time, median of alternating rounds (the machine may be shared)
    plant = _Slave(fmus["Plant"], "plant")
    hifi = _Slave(fmus["PlantHiFi"], "hifi") if "PlantHiFi" in fmus else None
    plant_times, hifi_times, done = [], [], [0, 0]
    per_round = max(steps // ROUNDS, 1)

    def stepper(slave, i):
        def step(k):
            slave.fmu.doStep(done[i] * h, h)
            done[i] += 1
        return step
    for _ in range(ROUNDS):
        plant_times.append(_per_call(stepper(plant, 0), per_round))
        if hifi is not None:
            hifi_times.append(_per_call(stepper(hifi, 1), per_round))
    plant_step = statistics.median(plant_times)
    hifi_step = statistics.median(hifi_times) if hifi is not None else None
    plant.close()
    if hifi is not None:
        hifi.close()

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
    return {"plant_doStep": plant_step, "macro_step": macro_step, "hifi_doStep": hifi_step}


def main(argv=None) -> int:
    """Runs the FMU stepping benchmark for ``argv`` (``--fmus``, ``--steps``) and prints the
    figures; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmus", metavar="DIR", help="folder with built FMUs (default: build "
                        "into a temporary folder)")
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args(argv)
    tmp = None
    if args.fmus:
        fmus = {n: Path(args.fmus) / f"{n}.fmu"
                for n in ("Plant", "Sensors", "Controller", "PlantHiFi")}
    else:
        tmp = tempfile.mkdtemp(prefix="fmu-bench-")
        fmus = build_fmus(out_dir=tmp, models=["Plant", "Sensors", "Controller", "PlantHiFi"])
    try:
        r = benchmark(fmus, args.steps)
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"CPU time, median of {ROUNDS} alternating rounds:")
    print(f"Plant doStep of 1 ms (10 RK4 sub-steps): {r['plant_doStep'] * 1e6:8.1f} us")
    if r["hifi_doStep"] is not None:
        print(f"PlantHiFi doStep of 1 ms (every effect on, 10 RK4 sub-steps): "
              f"{r['hifi_doStep'] * 1e6:8.1f} us (target <= 20 us)")
    print(f"3-FMU macro step (plant, sensors, controller, connections via fmpy): "
          f"{r['macro_step'] * 1e6:8.1f} us")
    print(f"real-time factor of the closed loop at 1 ms: {1e-3 / r['macro_step']:.0f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
