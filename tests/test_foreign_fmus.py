"""FMUs of other tools, as the Modelica Reference FMUs use FMI 2.0: a unit declared through a
SimpleType (Ball, like BouncingBall), dimensionless outputs whose start values are
initial="exact" (Vdp, like VanDerPol). Both are minimal C FMUs of tests/fmus/twostate.c; the
truth is FMPy's simulation of the same FMUs."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from c_fmus import build_c_fmu, single_ssp
from fmpy import simulate_fmu

from verifier.errors import InputError
from verifier.log.reader import read_log
from verifier.master import simulate
from verifier.master.fmu import FMUInstance
from verifier.requirements.signals import catalog_from_ssp


@pytest.fixture(scope="module")
def ball(tmp_path_factory):
    d = tmp_path_factory.mktemp("ball")
    fmu = build_c_fmu("twostate", d, name="ball", defines=("MODEL_BALL",))
    return fmu, d


@pytest.fixture(scope="module")
def vdp(tmp_path_factory):
    d = tmp_path_factory.mktemp("vdp")
    fmu = build_c_fmu("twostate", d, name="vdp", defines=("MODEL_VDP",))
    return fmu, single_ssp(fmu, "vdp", d / "Vdp.ssp")


def _ball_ssp(fmu, d, connector_unit="m"):
    """Ball in an SSP whose connector for h says unit="m", as a hand-written SSD would."""
    from verifier.system.closed_loop import structure_from_fmus
    from verifier.system.ssp_write import write_ssp
    system = structure_from_fmus("Ball", {"ball": fmu}, [])
    system.components["ball"].connectors["h"].unit = connector_unit
    return write_ssp(system, d / f"Ball_{connector_unit}.ssp")


def test_variable_records_take_units_through_the_declared_type(ball):
    fmu, _ = ball
    inst = FMUInstance("ball", fmu)
    h, v, g, e = (inst.variables[n] for n in ("h", "v", "g", "e"))
    assert (h.unit, h.declared_type, h.min, h.max, h.nominal) == ("m", "Position", -10, 10, 1)
    assert (v.unit, g.unit) == ("m/s", "m/s2")
    assert (e.unit, e.min, e.max) == (None, 0.5, 1.0)     # its own attributes, no type


def test_connector_unit_through_simple_type_runs_and_is_logged(ball, tmp_path):
    fmu, d = ball
    ssp = _ball_ssp(fmu, d, "m")
    run = simulate(ssp=ssp, duration=2.0, step=1e-3, log=tmp_path / "b.mcap")
    assert run.status == "completed"
    ref = simulate_fmu(str(fmu), stop_time=2.0, step_size=1e-3, output_interval=1e-3,
                       output=["h", "v"])
    # FMPy sums its time (t += h), the master computes t_k = k h: the last digits differ
    np.testing.assert_allclose(run["ball.h"].values, ref["h"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run["ball.v"].values, ref["v"], rtol=0, atol=1e-12)
    assert run["ball.h"].unit == "m" and run["ball.v"].unit == "m/s"
    data = read_log(tmp_path / "b.mcap")
    assert data.signals["ball.h"].unit == "m" and data.signals["ball.v"].unit == "m/s"
    # another unit for the same variable is still refused, naming the FMU's unit
    with pytest.raises(InputError, match="unit 'm/s' contradicts the FMU, whose variable is "
                                         "in 'm'"):
        simulate(ssp=_ball_ssp(fmu, d, "m/s"), duration=0.1, step=1e-3)


def test_catalogue_and_requirements_on_a_simple_type_unit(ball, tmp_path):
    fmu, d = ball
    ssp = _ball_ssp(fmu, d, "m")
    cat = catalog_from_ssp(ssp)
    assert cat["ball.h"].unit == "m" and cat["ball.v"].unit == "m/s"
    ref = simulate_fmu(str(fmu), stop_time=2.0, step_size=1e-3, output_interval=1e-3,
                       output=["h"])
    req = tmp_path / "ball.yaml"
    req.write_text(f"""\
id: ball
title: Ball stays below its start
source: test
system: {ssp}
scenario:
  duration: 2 s
  step: 1 ms
requirements:
  - id: height
    text: The height stays below 105 cm.
    source: test
    always: {{signal: ball.h, below: 105 cm}}
""")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", str(req), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    r = json.loads((out / "results.json").read_text())["requirements"][0]
    assert r["passed"] and r["unit"] == "cm"
    assert r["margin"] == pytest.approx(105 - 100 * ref["h"].max(), abs=1e-9)


@pytest.mark.parametrize("bound,scale", [("2.1", 1.0), ("'2.1 dimensionless'", 1.0),
                                         ("'210 %'", 100.0)])
def test_dimensionless_bounds(vdp, tmp_path, bound, scale):
    fmu, ssp = vdp
    ref = simulate_fmu(str(fmu), stop_time=10.0, step_size=1e-2, output_interval=1e-2,
                       output=["x0"])
    req = tmp_path / "vdp.yaml"
    req.write_text(f"""\
id: vdp
title: Van der Pol amplitude
source: test
system: {ssp}
scenario:
  duration: 10 s
  step: 10 ms
requirements:
  - id: amplitude
    text: x0 stays below 2.1.
    source: test
    always: {{signal: vdp.x0, abs: true, below: {bound}}}
""")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", str(req), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    r = json.loads((out / "results.json").read_text())["requirements"][0]
    assert r["margin"] == pytest.approx(scale * (2.1 - np.abs(ref["x0"]).max()), abs=1e-9)


def test_dimensionless_sweep_and_bad_bound(vdp, tmp_path):
    fmu, ssp = vdp
    req = tmp_path / "sweep.yaml"
    req.write_text(f"""\
id: vdp-sweep
title: Van der Pol over mu
source: test
system: {ssp}
scenario:
  duration: 10 s
  step: 10 ms
sweep:
  parameters.vdp.mu: [0.5, 1, 1.5]
requirements:
  - id: amplitude
    text: x0 stays below 2.1.
    source: test
    always: {{signal: vdp.x0, abs: true, below: 2.1}}
""")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", str(req), "--out", str(out)],
                          capture_output=True, text=True)
    res = json.loads((out / "results.json").read_text())
    margins = {float(pt["values"]["parameters.vdp.mu"]):
               {r["id"]: r["margin"] for r in pt["requirements"]}["amplitude"]
               for pt in res["sweep"]["points"]}
    assert sorted(margins) == [0.5, 1.0, 1.5]
    for mu in (0.5, 1.0, 1.5):
        ref = simulate_fmu(str(fmu), stop_time=10.0, step_size=1e-2, output_interval=1e-2,
                           start_values={"mu": mu}, output=["x0"])
        want = 2.1 - np.abs(ref["x0"]).max()
        assert margins[mu] == pytest.approx(want, abs=1e-9), mu
    assert proc.returncode in (0, 1)
    # a bare number for a signal with a unit is refused, naming the signal's unit
    bad = tmp_path / "bad.yaml"
    bad.write_text(req.read_text().replace("vdp.x0, abs: true, below: 2.1",
                                           "vdp.x0, abs: true, below: 2.1 m"))
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", str(bad), "--out",
                           str(tmp_path / "o2")], capture_output=True, text=True)
    assert proc.returncode == 2 and "bad.yaml:" in proc.stderr and "below" in proc.stderr


def test_start_value_of_an_exact_initial_output(vdp):
    fmu, ssp = vdp
    run = simulate(ssp=ssp, duration=5.0, step=1e-2, parameters={"vdp.x0": 1.0})
    ref = simulate_fmu(str(fmu), stop_time=5.0, step_size=1e-2, output_interval=1e-2,
                       start_values={"x0": 1.0}, output=["x0", "x1"])
    assert run["vdp.x0"].values[0] == 1.0
    np.testing.assert_allclose(run["vdp.x0"].values, ref["x0"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(run["vdp.x1"].values, ref["x1"], rtol=0, atol=1e-12)
    # a calculated variable is still refused
    with pytest.raises(InputError, match="only parameters, inputs and start values"):
        simulate(ssp=ssp, duration=0.1, step=1e-2, parameters={"vdp.der(x0)": 1.0})


@pytest.mark.parametrize("field,text", [
    ("initial_state", "  initial_state: {theta: 5 deg}\n"),
    ("setpoint", "  setpoint: {kind: constant, value: 1 m}\n"),
    ("push", "  push: {time: 1 s, force: 2 N, duration: 0.1 s}\n"),
    ("seed", "  seed: 7\n"),
])
def test_scenario_fields_without_a_target_are_refused(vdp, tmp_path, field, text):
    fmu, ssp = vdp
    req = tmp_path / "f.yaml"
    req.write_text(f"""\
id: vdp-fields
title: fields nothing consumes
source: test
system: {ssp}
scenario:
  duration: 2 s
  step: 10 ms
{text}requirements:
  - id: amplitude
    text: x0 stays below 2.1.
    source: test
    always: {{signal: vdp.x0, abs: true, below: 2.1}}
""")
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", str(req), "--out",
                           str(tmp_path / "o")], capture_output=True, text=True)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    err = proc.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err
    assert "f.yaml:8:" in err and field in err and "nothing in the system consumes" in err
