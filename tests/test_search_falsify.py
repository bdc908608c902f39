"""Falsification (verify falsify) on a toy system whose worst case is known analytically.

Toy: two integrator FMUs in a chain, a.y = a.x0 (no input) feeds b.u, so
b.y(t) = b.x0 + a.x0 * t exactly (the integrator is exact for a held input). Over
a.x0, b.x0 in [-1 m, 1 m] and t in [0, 1 s], max |b.y| = max(|b.x0|, |b.x0 + a.x0|), whose
largest value over the box is 2 m at the corners (1, 1) and (-1, -1). A bound of 1.9 m is
violated only in two corner triangles (1/400 of the box); a bound of 2.05 m never is, and its
smallest margin is 0.05 m.
"""

import json
import statistics
from pathlib import Path

import pytest

from test_master_toyfmu import toy_ssp
from verifier.cli import main
from verifier.search.batch import PointResult
from verifier.search.falsify import FalsifySpec, falsify
from verifier.search.space import Box, Dimension

TOY = """id: toy
title: Ramp of a chain of two integrators
system: Toys.ssp
scenario: {{duration: 1 s, step: 10 ms}}
falsify:
  vary:
    parameters.a.x0: [-1 m, 100 cm]
    parameters.b.x0: [-1 m, 1 m]
  budget: {budget}
requirements:
  - id: bounded
    text: "|b.y| stays below {bound} m"
    always: {{signal: b.y, abs: true, below: {bound} m}}
"""


@pytest.fixture(scope="module")
def toy_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("toy_falsify")
    toy_ssp(out, {"a": "integrator", "b": "integrator"}, [("a", "y", "b", "u")])
    return out


def _file(toy_dir: Path, name: str, bound: float, budget: int) -> Path:
    path = toy_dir / f"{name}.yaml"
    path.write_text(TOY.format(bound=bound, budget=budget))
    return path


def _worst_abs(a: float, b: float) -> float:
    """max over t in [0, 1 s] of |b + a t| (analytic)."""
    return max(abs(b), abs(b + a))


def test_counterexample_found_within_budget(toy_dir, capsys):
    out = toy_dir / "found"
    rc = main(["falsify", str(_file(toy_dir, "found", 1.9, 60)), "--out", str(out),
               "--jobs", "1"])
    text = capsys.readouterr().out
    assert rc == 1, text
    assert "FALSIFIED" in text
    res = json.loads((out / "results.json").read_text())
    f = res["falsification"]
    assert f["trials"] == 1 and f["falsified"] == 1 and f["simulations"][0] <= 60
    best = f["best"]
    a = best["values"]["parameters.a.x0"]
    b = best["values"]["parameters.b.x0"]
    # the counterexample lies in the analytic violation region, with the analytic margin
    assert _worst_abs(a, b) > 1.9
    assert best["margins_in_unit"]["bounded"] == pytest.approx(1.9 - _worst_abs(a, b), abs=1e-9)
    assert best["robustness"] == pytest.approx((1.9 - _worst_abs(a, b)) / 1.9, abs=1e-9)
    # the report re-ran it: its log, a failing verdict and the margin plot
    assert res["passed"] is False and Path(res["log"]).is_file()
    assert res["requirements"][0]["margin"] == pytest.approx(1.9 - _worst_abs(a, b), abs=1e-9)
    assert "margin against simulations" in (out / "index.html").read_text()
    assert "## Falsification" in (out / "report.md").read_text()


def test_not_falsified_where_no_counterexample_exists(toy_dir, capsys):
    out = toy_dir / "none"
    rc = main(["falsify", str(_file(toy_dir, "none", 2.05, 40)), "--out", str(out),
               "--jobs", "1"])
    text = capsys.readouterr().out
    assert rc == 0, text
    res = json.loads((out / "results.json").read_text())
    f = res["falsification"]
    assert f["falsified"] == 0 and f["simulations"] == [40]
    assert f["verdict"] == "not falsified within 40 simulations per trial (1 trials)"
    assert "NOT FALSIFIED" in text and "not falsified within 40 simulations" in text
    # never below the true minimum margin (0.05 m), and the search got close to it
    low = f["best"]["margins_in_unit"]["bounded"]
    assert 0.05 - 1e-9 <= low <= 0.05 + 0.1
    assert res["passed"] is True


@pytest.mark.slow
def test_same_seed_same_result_for_any_number_of_workers(toy_dir, capsys):
    results = []
    for jobs in ("1", "2"):
        out = toy_dir / f"det{jobs}"
        main(["falsify", str(_file(toy_dir, "det", 2.05, 10)), "--out", str(out),
              "--jobs", jobs, "--seed", "5"])
        results.append(json.loads((out / "results.json").read_text())["falsification"])
    capsys.readouterr()
    assert results[0] == results[1]


@pytest.mark.slow
def test_falsify_on_an_external_dask_cluster_gives_the_result_of_one_job(toy_dir, capsys):
    """The search runs on the campaigns' executor: a real scheduler and worker process
    started here on localhost give the same falsification as the runs in this process."""
    from dask_cluster import external_cluster
    path = _file(toy_dir, "ext", 1.9, 12)
    results = {}
    main(["falsify", str(path), "--out", str(toy_dir / "ext1"), "--jobs", "1", "--seed", "3"])
    results["jobs1"] = json.loads((toy_dir / "ext1" / "results.json").read_text())
    with external_cluster(toy_dir / "cluster", workers=2) as address:
        main(["falsify", str(path), "--out", str(toy_dir / "ext2"), "--seed", "3",
              "--scheduler", address])
        results["external"] = json.loads((toy_dir / "ext2" / "results.json").read_text())
    capsys.readouterr()
    a, b = (results[k]["falsification"] for k in ("jobs1", "external"))
    assert a == b
    assert a["trials"] == 1 and len(a["simulations"]) == 1 and 1 <= a["simulations"][0] <= 12


# --------------------------------------------------------------------------------------
# the optimizer against the baseline, on the same analytic problem (no simulator: the
# comparison is a property of the search, and needs hundreds of evaluations)

BOUND = 1.8   # violation region: two corner triangles, 1/100 of the box


def _analytic(method, trial):
    def evaluate(points):
        out = []
        for p in points:
            a, b = (float(p[k].split()[0]) for k in ("a", "b"))
            margin = BOUND - _worst_abs(a, b)
            out.append(PointResult(values=p, passed=margin >= 0, margins={"r": margin / BOUND}))
        return out
    return evaluate


def test_cma_beats_random_sampling_in_mean_simulations():
    box = Box((Dimension("a", -1.0, 1.0, "m"), Dimension("b", -1.0, 1.0, "m")))
    spec = FalsifySpec(box=box, requirements=None, budget=300, trials=12, seed=3)
    cma = falsify(_analytic, spec, method="cma").statistics()
    rnd = falsify(_analytic, spec, method="random").statistics()
    # random sampling: geometric with p = 1/100 (mean 100, truncated at the budget)
    assert 30 < rnd["mean_simulations_all_trials"] < 250
    assert cma["falsified"] == 12 and cma["rate"] >= rnd["rate"]
    assert cma["mean_simulations_all_trials"] < 0.5 * rnd["mean_simulations_all_trials"]


def test_trials_are_deterministic_and_independent():
    box = Box((Dimension("a", -1.0, 1.0, "m"), Dimension("b", -1.0, 1.0, "m")))
    spec = FalsifySpec(box=box, requirements=None, budget=300, trials=4, seed=9)
    one = falsify(_analytic, spec, method="random").to_dict()
    two = falsify(_analytic, spec, method="random").to_dict()
    assert one == two
    assert len({t["seed"] for t in one["per_trial"]}) == 4
    assert len(set(one["simulations"])) > 1


# --------------------------------------------------------------------------------------
# bad falsify blocks: one line naming file, line and field, exit 2

BAD = {
    "bounds_reversed": ("    parameters.a.x0: [1 m, -1 m]\n", "falsify.vary.parameters.a.x0.1",
                        "is not above"),
    "wrong_dimension": ("    push.force: [0 s, 6 s]\n", "falsify.vary.push.force",
                        "push"),
    "seed": ("    seed: [1 m, 2 m]\n", "falsify.vary.seed", ""),
    "missing_unit": ("    parameters.a.x0: [0, 1 m]\n", "falsify.vary.parameters.a.x0.0",
                     "unit"),
    "one_bound": ("    parameters.a.x0: [1 m]\n", "falsify.vary.parameters.a.x0",
                  ""),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_falsify_block_is_located(toy_dir, case, capsys):
    line, field, needle = BAD[case]
    text = TOY.format(bound=1.9, budget=10).replace("    parameters.a.x0: [-1 m, 100 cm]\n",
                                                     line)
    path = toy_dir / f"bad_{case}.yaml"
    path.write_text(text)
    rc = main(["falsify", str(path), "--out", str(toy_dir / f"bad_{case}")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.count("\n") == 0 and "Traceback" not in err
    assert err.startswith(f"error: {path}:7: {field}:"), err
    assert needle in err


def test_unknown_requirement_and_no_block(toy_dir, capsys):
    text = TOY.format(bound=1.9, budget=10).replace("  budget: 10\n",
                                                     "  requirements: [bounde]\n")
    path = toy_dir / "bad_req.yaml"
    path.write_text(text)
    assert main(["falsify", str(path)]) == 2
    err = capsys.readouterr().err
    assert "falsify.requirements.0" in err and "bounded" in err   # did you mean
    plain = toy_dir / "plain.yaml"
    plain.write_text("\n".join(l for l in TOY.format(bound=1.9, budget=10).splitlines()
                               if "falsify" not in l and "parameters." not in l
                               and "budget" not in l and "vary" not in l) + "\n")
    assert main(["falsify", str(plain)]) == 2
    assert "no 'falsify:' block" in capsys.readouterr().err


def test_ctrl_c_keeps_the_finished_trials():
    box = Box((Dimension("a", -1.0, 1.0, "m"), Dimension("b", -1.0, 1.0, "m")))
    spec = FalsifySpec(box=box, requirements=None, budget=300, trials=3, seed=1)

    def evaluator_for(method, trial):
        if trial == 1:
            def interrupted(points):
                raise KeyboardInterrupt
            return interrupted
        return _analytic(method, trial)

    camp = falsify(evaluator_for, spec, method="cma")
    assert camp.complete is False and len(camp.trials) == 1
    assert camp.to_dict()["complete"] is False and camp.to_dict()["trials"] == 1
