"""Design tuning (verify tune): the optimizer reaches the known optimum of a toy objective,
and the command writes a design file that ``verify --design`` re-verifies with the margins
tuning.json reports."""

import json
import math

import pytest
import yaml

from verifier.cli import main
from verifier.errors import InputError
from verifier.search.tune import DesignEvaluation, default_point, design_mapping, parse_vary, tune
from verifier.units import parse_quantity

# optimum of the toy objective: u_max = 0.02 N m, x_max[0] = 0.6 cm (default 0.0153 N m, 1 cm)
U_OPT, X_OPT = 0.02, 0.006


def _toy(design: dict) -> DesignEvaluation:
    """min(1 - |ln(u/u*)|, 1 - |ln(x/x*)|): 1 at the optimum, smaller elsewhere."""
    u = parse_quantity(design["u_max"], "N*m")
    x = parse_quantity(design["x_max"][0], "m")
    margins = {"u": 1 - abs(math.log(u / U_OPT)), "x": 1 - abs(math.log(x / X_OPT))}
    return DesignEvaluation(design, min(margins.values()), {"toy": margins}, True)


def test_tuning_reaches_the_known_optimum_of_a_toy_objective():
    box = parse_vary(["design.u_max=0.005 N*m..0.08 N*m", "design.x_max.0=0.2 cm..4 cm"])
    result = tune(_toy, box, budget=120, seed=2)
    # the first evaluation is the default design
    assert result.before.design["u_max"] == "0.0153 N*m"
    assert result.before.objective == pytest.approx(min(1 - abs(math.log(0.0153 / U_OPT)),
                                                        1 - abs(math.log(0.01 / X_OPT))))
    best = result.after.design
    assert parse_quantity(best["u_max"], "N*m") == pytest.approx(U_OPT, rel=0.03)
    assert parse_quantity(best["x_max"][0], "m") == pytest.approx(X_OPT, rel=0.03)
    assert result.after.objective > 0.97
    # the entries of x_max that are not varied keep their defaults
    assert best["x_max"][1:] == ["20 deg", "1.51 cm/s", "1 rpm"]
    again = tune(_toy, box, budget=120, seed=2)
    assert [e.objective for e in again.evaluations] == [e.objective for e in result.evaluations]


def test_vary_defaults_and_errors():
    box = parse_vary(["design.x_max", "design.R_v.1"])
    assert [d.path for d in box.dimensions] == [f"design.x_max.{i}" for i in range(4)] + \
        ["design.process_noise.1"]
    d0 = box.dimensions[0]
    assert (d0.low, d0.high, d0.unit, d0.log) == (0.25, 4.0, "cm", True)
    assert default_point(box) == pytest.approx([0.5] * 5)
    assert design_mapping(box, box.values([0.5] * 5))["x_max"] == ["1 cm", "20 deg",
                                                                 "1.51 cm/s", "1 rpm"]
    for bad, needle in [("design.x_mx", "did you mean"), ("x_max", "expected design."),
                        ("design.u_max.2", "single value"), ("design.x_max.7", "4 entries"),
                        ("design.u_max=1 s..2 s", "design.u_max"),
                        ("design.x_max=1 cm..2 cm", "one entry"),
                        ("design.u_max=0.02 N*m..0.01 N*m", "LOW < HIGH")]:
        with pytest.raises(InputError, match=needle):
            parse_vary([bad])


SHORT = """id: short_sine
title: Short sine run
scenario:
  duration: 2 s
  step: 1 ms
  seed: 1
  setpoint: {kind: sine, amplitude: 0.05 m, period: 6 s}
requirements:
  - id: tracking
    text: follows within 10 cm, 1 s lag
    tracks: {signal: plant.x_t, reference: scenario.x_ref, tolerance: 10 cm, lag: 1 s}
  - id: wheel-speed
    text: below 110 rpm
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
"""


def test_tune_command_writes_a_design_that_verify_reproduces(tmp_path, capsys):
    req = tmp_path / "short.yaml"
    req.write_text(SHORT)
    design = tmp_path / "designs" / "tuned.yaml"
    rc = main(["tune", str(req), "--vary", "design.x_max.0", "--budget", "3", "--seed", "1",
               "--out", str(design), "--jobs", "1"])
    assert rc == 0, capsys.readouterr()
    data = json.loads((tmp_path / "designs" / "tuning.json").read_text())
    assert len(data["evaluations"]) == 3
    assert data["objective_before"] == data["evaluations"][0]["objective"]
    assert data["objective_after"] == max(e["objective"] for e in data["evaluations"])
    written = yaml.safe_load(design.read_text())
    assert written["design"] == data["design_after"]
    # verify --design gives the margins tuning.json reports for the tuned design
    out = tmp_path / "report"
    assert main([str(req), "--design", str(design), "--out", str(out), "--jobs", "1"]) == 0
    res = json.loads((out / "results.json").read_text())
    after = data["margins_after"][str(req)]
    for r in res["requirements"]:
        assert r["margin"] == pytest.approx(after[r["id"]]["value"], rel=1e-12)
    # and the smallest normalised margin is the objective: tracking / 5 cm, speed / 110 rpm
    norm = min(res["requirements"][0]["margin"] / 10, res["requirements"][1]["margin"] / 110)
    assert norm == pytest.approx(data["objective_after"], rel=1e-12)

