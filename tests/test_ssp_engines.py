"""The exported SSP runs unchanged in other engines: ecos and fmpy.ssp.

ecos (PyPI ``ecospy``; its binary needs Debian's ``libtbb12``) runs
``ecos simulate --path BalancingRobot.ssp --stepSize 0.001 --stopTime 10`` and writes
``BalancingRobot.csv`` with one row per communication point: row k is at time k h (computed
by ecos by accumulation) and holds the values after k steps, the row k = 0 the initialized
values. Its fixed-step algorithm steps every instance with the inputs transferred after the
previous step, i.e. Jacobi, so it must agree with our Jacobi run to the CSV's printed precision
(6 decimals). ecos applies an SSV parameter set only with ``--parameterSet``; the export
compiles the scenario's values into the FMUs' start values, so the plain command runs the
scenario.

ecos accumulates time as well (t += h). Our trial with a sine setpoint: x_ref evaluated at
the accumulated time differs from ours by ~5e-15 m; the quantized feedback (encoder counts,
int16 IMU readings) does not act on sub-LSB differences, so the open-loop unstable plant
amplifies them (about e^(7.7 t)) until a reading flips one LSB after ~2.9 s, after which the
runs differ visibly. The comparison below therefore uses a step setpoint and a push whose
edges (1 s, 6 s, 6.1 s) fall on the same step with accumulated and computed time; with them
the two engines agree to the CSV's last digit over the whole 10 s, noise included.

``fmpy.ssp.simulate_ssp`` time alignment, compared with ours (documented by the assertions):

1. a row labelled t holds the values *after* the step from t, i.e. at t + h (ours: at t);
2. connector values start at 0.0, not at the initialized outputs: the first step runs with all
   inputs zero (e.g. the sensors see imu_az = 0 instead of g);
3. time is accumulated (t += h): after 4000 steps of 1 ms it is 3.9999999999996705, where
   our master computes t_k = t0 + k h; the Scenario FMU compares the push's ends with a
   tolerance far below a step, so a push at exactly t = 4 s still starts at the same
   communication point in both (before, it started one step later in fmpy);
4. the loop runs while t < stopTime, hence one step more here (10001 steps for 10 s);
5. the SSD's parameter bindings are not applied (only a parameter_set argument), which the
   compiled-in start values make irrelevant.
Apart from these, it is the same Jacobi scheme: with a scenario whose initial outputs are
zero, rows agree exactly with our values one step later up to the first edge that the
accumulated time moves.
"""

from __future__ import annotations

import csv
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from test_master_toyfmu import project_ssp
from verifier.master import export_scenario_ssp, simulate
from verifier.scenario import scenario_from_text

LQG = """
scenario:
  duration: 10 s
  seed: 11
  initial_state: {theta: 2 deg}
  setpoint: {kind: step, time: 1 s, final: 0.2 m}
  push: {time: 6 s, force: 1 N, duration: 100 ms}
"""

ZERO_START = """
scenario:
  duration: 10 s
  setpoint: {kind: step, time: 1 s, final: 0.2 m}
  push: {time: 4 s, force: 2 N, duration: 0.1 s}
  parameters:
    controller.full_state: true
    sensors.noise: false
"""


def _ecos_binary(work: Path) -> str:
    """The ecos command line. The ecospy wheel ships it without the executable bit (and pip
    puts its script copy in .venv/Scripts), so an executable copy is made in ``work``."""
    try:
        import ecospy
    except ImportError:
        pytest.skip("ecos is not installed (pip install ecospy; its binary needs libtbb12)")
    exe = shutil.which("ecos")
    if exe is None:
        shipped = Path(ecospy.__file__).parent / "binaries" / "ecos"
        if not shipped.is_file():
            pytest.skip(f"ecospy has no ecos binary for this platform ({shipped})")
        exe = str(work / "ecos")
        shutil.copyfile(shipped, exe)
        Path(exe).chmod(0o755)
    cp = subprocess.run([exe, "--version"], capture_output=True, text=True)
    if cp.returncode != 0:
        pytest.skip(f"the ecos binary does not run here (needs libtbb12?): "
                    f"{(cp.stderr or cp.stdout).strip()[:200]}")
    return exe


def _read_ecos_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = [h.strip() for h in rows[0]]

    def num(x):
        x = x.strip()
        return {"true": 1.0, "false": 0.0}.get(x, None) if x in ("true", "false") else float(x)
    return header, np.array([[num(x) for x in r] for r in rows[1:]])


@pytest.mark.slow
def test_ecos_runs_the_exported_ssp_like_our_jacobi(tmp_path):
    exe = _ecos_binary(tmp_path)
    scenario = scenario_from_text(LQG)
    ssp = export_scenario_ssp(scenario, tmp_path / "BalancingRobot.ssp", ssp=project_ssp())
    cp = subprocess.run([exe, "simulate", "--path", "BalancingRobot.ssp", "--stepSize",
                         "0.001", "--stopTime", "10"], cwd=tmp_path, capture_output=True,
                        text=True, timeout=300)
    assert cp.returncode == 0, cp.stderr[-2000:]
    header, data = _read_ecos_csv(tmp_path / "BalancingRobot.csv")
    assert data.shape[0] == 10001
    np.testing.assert_allclose(data[:, header.index("time")], np.arange(10001) * 1e-3,
                               atol=1e-9)
    ours = simulate(scenario, ssp=ssp, scheme="jacobi")
    gs = simulate(scenario, ssp=ssp, scheme="gauss-seidel")
    assert ours.status == "completed"
    compared = 0
    for col, name in enumerate(header):
        if "::" not in name:
            continue
        comp, rest = name.split("::", 1)
        var, _, kind = rest.partition("[")
        key = f"{comp}.{var}"
        if key not in ours.signals:
            continue  # parameters are columns in ecos' CSV
        mine = ours[key].values.astype(float)
        if kind.startswith("REAL"):
            # printed with 6 decimals: agreement to half a unit of the last digit
            assert np.max(np.abs(mine - data[:, col])) <= 0.5e-6 + 1e-12, key
        else:
            np.testing.assert_array_equal(mine, data[:, col], err_msg=key)
        compared += 1
    assert compared >= 40
    # and it is Jacobi: our Gauss-Seidel run is visibly different
    theta = data[:, header.index("plant::theta[REAL]")]
    assert np.max(np.abs(gs["plant.theta"].values - theta)) > 1e-4


def test_fmpy_ssp_time_alignment(tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    scenario = scenario_from_text(ZERO_START)
    ssp = export_scenario_ssp(scenario, tmp_path / "ZeroStart.ssp", ssp=project_ssp())
    fm = simulate_ssp(str(ssp), stop_time=10.0, step_size=1e-3)
    ours = simulate(scenario, ssp=ssp, scheme="jacobi")
    t = fm["time"]
    # 4. one step more than 10 s / 1 ms
    assert len(fm) == 10001 and ours.steps == 10000
    # 3. accumulated time
    assert t[4000] == sum([1e-3] * 4000) < 4.0
    # 1. row k (labelled t_k) = our values at t_k+1, exactly, until the push edge at 4 s
    n = 3990
    for name in ("plant.x_t", "plant.theta", "plant.x_t_dot", "controller.torque_cmd",
                 "scenario.x_ref", "sensors.encoder_counts"):
        np.testing.assert_array_equal(fm[name][:n].astype(float),
                                      ours[name].values[1:n + 1].astype(float), err_msg=name)
    # 3. accumulated time does not move the push: it starts at the same point, 4 s
    first_fm = int(np.nonzero(fm["scenario.push_force"])[0][0])
    first_ours = int(np.nonzero(ours["scenario.push_force"].values)[0][0])
    assert ours["scenario.push_force"].t[first_ours] == 4.0
    assert first_fm + 1 == first_ours  # row label k holds the value at k + 1 ...
    assert t[first_fm] + 1e-3 == pytest.approx(4.0, abs=1e-9)  # ... the value at 4 s
    # 2. first step with zero inputs: the sensors saw imu_az = 0, not g
    g_counts = ours["sensors.accel_z_raw"].values[1]
    assert g_counts > 10000 and fm["sensors.accel_z_raw"][0] == 0
