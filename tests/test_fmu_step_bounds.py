"""Every FMU loop is bounded per fmi2DoStep: the Plant by 1e6 RK4 sub-steps, the Sensors and
the Controller by 1e6 samples. A step beyond the bound (a huge h, a tiny sample_period or
max_step) returns fmi2Error at once with a message naming the bound, before any work; a
step within it runs. Each case runs in a child process with a time limit, so a regression
is a failed test, not a hung suite."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from test_fmu_support import built_fmus

DRIVER = r"""
import json, sys, time
sys.path.insert(0, {tests!r})
from pathlib import Path
from test_fmu_support import Instance
name, params, h = json.loads(sys.argv[1])
inst = Instance(Path({fmus!r}[name]), "bound").init(**params)
t0 = time.process_time()
status = inst.status_of("fmi2DoStep", 0.0, h, 1)
print(json.dumps({{"status": status, "errors": inst.errors(),
                   "cpu": time.process_time() - t0}}))
"""

SENSOR_IN = dict(imu_omega=0.3, imu_az=9.0, motor_angle=1.0, motor_speed=2.0)


def _step(name: str, params: dict, h: float, timeout: float = 60.0) -> dict:
    fmus = {k: str(v) for k, v in built_fmus()[0].items()}
    code = DRIVER.format(tests=str(Path(__file__).parent), fmus=fmus)
    cp = subprocess.run([sys.executable, "-c", code, json.dumps([name, params, h])],
                        capture_output=True, text=True, timeout=timeout)
    assert cp.returncode == 0, cp.stderr
    return json.loads(cp.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name, params, h, fragment", [
    ("Sensors", SENSOR_IN, 1e6, "Sensors: step 1e+06 s needs 1e+09 samples"),
    ("Sensors", SENSOR_IN, 1e300, "more than the maximum 1000000 per fmi2DoStep"),
    ("Sensors", dict(SENSOR_IN, sample_period=1e-12), 1e-3, "samples of sample_period 1e-12 s"),
    ("Controller", {}, 1e6, "Controller: step 1e+06 s needs 1e+09 samples of period"),
    ("Controller", dict(period=1e-12), 1e-3, "more than the maximum 1000000 per fmi2DoStep"),
    ("Plant", dict(max_step=1e-11), 1e-3, "needs 1e+08 RK4 sub-steps of max_step 1e-11 s"),
    ("Plant", {}, 1e300, "more than the maximum 1000000 per fmi2DoStep"),
])
def test_step_beyond_the_bound_is_an_error_with_a_message(name, params, h, fragment):
    out = _step(name, params, h)
    assert out["status"] == 3                    # fmi2Error
    assert any(fragment in m for m in out["errors"]), out["errors"]


@pytest.mark.parametrize("name, params, h", [
    ("Sensors", dict(SENSOR_IN, sample_period=1e-3 / 500_000), 1e-3),   # 500,000 samples
    ("Controller", dict(period=1e-3 / 500_000), 1e-3),
    ("Plant", dict(max_step=1e-3 / 500_000), 1e-3),                      # 500,000 sub-steps
])
def test_step_within_the_bound_runs(name, params, h):
    out = _step(name, params, h)
    assert out["status"] == 0 and not out["errors"], out
