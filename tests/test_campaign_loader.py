"""The campaign block: bad input is one line naming file, line, field (never the schema's
"is not valid under any of the given schemas"); relative values resolve against the nominal
vehicle, FMU parameters and scenario; --samples overrides the count."""

import pytest

from verifier.cli import main
from verifier.errors import InputError
from verifier.requirements.loader import requirement_file_from_text

BASE = """\
id: camp
title: campaign
source: test
scenario:
  duration: 1 s
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.3 s, force: 2 N, duration: 0.1 s}
campaign:
  samples: 6
  sampler: sobol
  seed: 7
  vary:
    vehicle.chassis.mass: {normal: {std: 5 %}}
    parameters.sensors.gyro_bias: {normal: {mean: 0 deg/s, std: 0.5 deg/s}}
    push.force: {uniform: {low: -20 %, high: +20 %}}
    design.u_max: {log-normal: {sigma: 0.1}}
  pass_probability: 0.9
requirements:
  - id: upright
    text: does not fall
    no_event: {signal: plant.fallen}
"""

BAD = [
    ("vehicle.chassis.mass: {normal: {std: 5 %}}", "vehicle.chassis.mass: {gaussian: {std: 5 %}}",
     13, "campaign.vary.vehicle.chassis.mass.gaussian", "unknown distribution 'gaussian'"),
    ("vehicle.chassis.mass: {normal: {std: 5 %}}", "vehicle.chassis.mass: 5 %",
     13, "campaign.vary.vehicle.chassis.mass", "expected one distribution"),
    ("vehicle.chassis.mass: {normal: {std: 5 %}}",
     "vehicle.chassis.mass: {normal: {std: 5 %}, uniform: {low: 1 kg, high: 2 kg}}",
     13, "campaign.vary.vehicle.chassis.mass", "got 2 keys (normal, uniform)"),
    ("vehicle.chassis.mass: {normal: {std: 5 %}}", "vehicle.chassis.mass: {normal: {sd: 5 %}}",
     13, "campaign.vary.vehicle.chassis.mass.normal.sd", "did you mean 'std'"),
    ("vehicle.chassis.mass: {normal: {std: 5 %}}", "vehicle.chassis.mass: {normal: {std: 5 s}}",
     13, "campaign.vary.vehicle.chassis.mass.normal.std", "cannot be converted to kg"),
    ("vehicle.chassis.mass: {normal: {std: 5 %}}", "vehicle.chassis.mas: {normal: {std: 5 %}}",
     13, "campaign.vary.vehicle.chassis.mas", "did you mean 'mass'"),
    ("vehicle.chassis.mass: {normal: {std: 5 %}}", "vehicle.chassis.mass: {normal: {std: 0.02}}",
     13, "campaign.vary.vehicle.chassis.mass.normal.std", "missing unit"),
    ("parameters.sensors.gyro_bias: {normal: {mean: 0 deg/s, std: 0.5 deg/s}}",
     "parameters.sensors.gyro_bias: {normal: {std: 5 %}}",
     14, "campaign.vary.parameters.sensors.gyro_bias.normal.std", "nominal value of 0"),
    ("push.force: {uniform: {low: -20 %, high: +20 %}}",
     "push.forse: {uniform: {low: -20 %, high: +20 %}}", 15, "campaign.vary.push.forse",
     "cannot sweep 'push.forse'"),
    ("push.force: {uniform: {low: -20 %, high: +20 %}}",
     "push.force: {uniform: {low: 20 %, high: -20 %}}", 15,
     "campaign.vary.push.force.uniform.high", "must be above low"),
    ("sampler: sobol", "sampler: sobl", 10, "campaign.sampler", "did you mean 'sobol'"),
    ("pass_probability: 0.9", "pass_probability: 99 %", 17, "campaign.pass_probability",
     "between 0 and 1"),
    ("pass_probability: 0.9", "pass_probabilty: 0.9", 17, "campaign.pass_probabilty",
     "did you mean 'pass_probability'"),
    ("samples: 6", "samples: many", 9, "campaign.samples", "whole number of samples"),
    ("design.u_max: {log-normal: {sigma: 0.1}}", "design.q: {log-normal: {sigma: 0.1}}",
     16, "campaign.vary.design.q", "cannot vary design input 'q'"),
    ("design.u_max: {log-normal: {sigma: 0.1}}", "seed: {uniform: {low: 1 s, high: 2 s}}",
     16, "campaign.vary.seed.uniform", "takes integers"),
]


@pytest.mark.parametrize("old,new,line,field,words", BAD, ids=[b[1][:40] for b in BAD])
def test_bad_campaign_is_located_and_says_what_to_write(old, new, line, field, words):
    assert old in BASE
    with pytest.raises(InputError) as info:
        requirement_file_from_text(BASE.replace(old, new), "camp.yaml")
    e = info.value
    assert (e.file, e.line, e.field) == ("camp.yaml", line, field)
    assert words in e.message and "is not valid under" not in e.message


def test_relative_values_resolve_against_the_nominal_model():
    rf = requirement_file_from_text(BASE, "camp.yaml")
    d = {v.path: v for v in rf.campaign.vary}
    # Table I: m_b = 0.5 kg; the push of the scenario 2 N; the paper's u_max 0.0153 N m
    assert d["vehicle.chassis.mass"].params == {"mean": 0.5, "std": pytest.approx(0.025)}
    assert d["push.force"].params == {"low": pytest.approx(1.6), "high": pytest.approx(2.4)}
    assert d["design.u_max"].params["median"] == pytest.approx(0.0153)
    bias = d["parameters.sensors.gyro_bias"]
    assert bias.unit == "rad/s" and bias.params["std"] == pytest.approx(0.5 * 3.141592653589793 / 180)
    values = rf.campaign.sample_values(4)
    assert [v["seed"] for v in values] == [v["seed"] for v in rf.campaign.sample_values(4)]
    assert len({v["seed"] for v in values}) == 4     # each sample its own noise seed


def test_cli_bad_campaign_one_line_exit_2(tmp_path, capsys):
    path = tmp_path / "c.yaml"
    path.write_text(BASE.replace("sampler: sobol", "sampler: grid"))
    assert main([str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: {path}:10: campaign.sampler: 'grid' is not one of random, "
                   "latin-hypercube, sobol"]
    assert main([str(path), "--samples", "0"]) == 2


def _run(i, margin, passed=None):
    from verifier.requirements.evaluate import RequirementResult
    from verifier.requirements.runs import RunOutcome
    ok = margin is not None and margin >= 0 if passed is None else passed
    r = RequirementResult(id="m", text="", source="", check="always", signal="s",
                          reference=None, passed=ok, margin=margin, unit="cm",
                          worst_time=None, message="")
    return RunOutcome(name=f"r{i}", values={}, status="completed", results=[r], log=None)


def test_keep_logs_modes_and_pruning_as_runs_arrive(tmp_path):
    from verifier.requirements.runs import LogKeeper, kept_runs
    margins = [5.0, -1.0, 3.0, None, 8.0, 1.0, 2.0, 9.0, 4.0, 7.0]
    runs = {i: _run(i, m) for i, m in enumerate(margins)}
    assert kept_runs(runs, "none") == set()
    assert kept_runs(runs, "all") == set(range(10))
    assert kept_runs(runs, "failed") == {1, 3}
    # failed ones, and the 5 lowest margins (a failure without a margin lowest of all)
    assert kept_runs(runs, "worst") == {1, 3, 5, 6, 2}
    # arriving one by one in any order, the keeper deletes exactly the logs not kept at the end
    keeper = LogKeeper("worst")
    for i in [7, 0, 9, 4, 2, 8, 6, 5, 3, 1]:
        log = tmp_path / f"r{i}.mcap"
        log.write_text("log")
        runs[i].log = str(log)
        keeper.add(i, runs[i])
    assert {p.name for p in tmp_path.iterdir()} == {f"r{i}.mcap" for i in (1, 2, 3, 5, 6)}
    assert [i for i, o in runs.items() if o.log] == [1, 2, 3, 5, 6]


def test_varied_vehicle_keeps_the_nominal_gains_varied_design_redesigns(tmp_path):
    """What robustness means: a campaign's vehicle value changes the plant (and sensors),
    the controller keeps the gains designed on the nominal vehicle; a design value
    re-derives them. Read back from the parameter record of each run's log."""
    from verifier.log.reader import read_log
    from verifier.requirements.runs import resolve_system, run_point
    from verifier.requirements.signals import default_catalog
    rf = requirement_file_from_text(BASE.replace("duration: 1 s", "duration: 0.05 s")
                                    .replace("time: 0.3 s", "time: 0.01 s")
                                    .replace("duration: 0.1 s", "duration: 0.01 s"), "c.yaml")
    rf.bind(default_catalog(rf.system))
    ssp = resolve_system(rf)
    params = {}
    for name, values in (("nominal", {}), ("mass", {"vehicle.chassis.mass": "0.6 kg"}),
                         ("umax", {"design.u_max": "0.03 N*m"})):
        log = tmp_path / f"{name}.mcap"
        run_point(rf, name, values, str(log), ssp=ssp)
        params[name] = read_log(log).metadata["parameters"]
    gains = [k for k in params["nominal"] if k.startswith("controller.K_")]
    assert len(gains) == 4
    assert float(params["mass"]["plant.m_b"]) == 0.6 and float(params["nominal"]["plant.m_b"]) == 0.5
    assert all(params["mass"][k] == params["nominal"][k] for k in gains)
    assert float(params["umax"]["plant.m_b"]) == 0.5
    assert any(params["umax"][k] != params["nominal"][k] for k in gains)


@pytest.mark.parametrize("verdict,complete,reason,expected", [
    ("fail", True, None, "fail"), ("fail", True, "known", "xfail"),
    ("incomplete", False, "known", "fail"), ("pass", True, None, "pass")])
def test_a_campaign_verdict_decides_the_file(verdict, complete, reason, expected):
    """A failing campaign fails the file although every nominal requirement passes; only an
    'expect: fail' excuses it, and never an interrupted one."""
    from types import SimpleNamespace
    from verifier.requirements.expect import classify
    res = {"passed": verdict == "pass", "requirements": [
        {"id": "a", "passed": True}], "sweep": None, "search": None,
        "campaign": {"verdict": verdict, "complete": complete}}
    rf = SimpleNamespace(expect_fail=reason, requirements=[SimpleNamespace(id="a",
                                                                            expect_fail=None)])
    assert classify(res, rf)["verdict"] == expected
