"""FMU instances kept between the runs of a process (verifier.master.pool), on the real
closed loop: a sweep and a campaign with reuse write byte-identical results.json (logs'
digests included) to the same runs with new instances (VERIFIER_REUSE_FMUS=0); a run after
one where the plant returned fmi2Error gives the results of a new instance, and the failed
instance is freed, not reset."""

import json

import numpy as np
import pytest

from verifier.cli import main
from verifier.master import pool
from verifier.master.run import simulate
from verifier.scenario import Scenario

# 1e-10 s of max_step needs 1e7 RK4 sub-steps per 1 ms step: the plant refuses its first
# fmi2DoStep with fmi2Error (fmus/common/fmu_steps.h), so the middle point's run fails
SWEEP = """\
id: reuse_sweep
title: Sweep with a failing point in the middle
source: test
scenario:
  duration: 1 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.3 s, force: 2 N, duration: 0.1 s}
sweep:
  parameters.plant.max_step: [0.1 ms, 1e-10 s, 0.1 ms, 0.05 ms]
requirements:
  - id: upright
    text: The vehicle does not fall.
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The gearbox output stays below 110 rpm.
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
"""

CAMPAIGN = """\
id: reuse_campaign
title: Campaign whose samples vary the vehicle, a sensor and the push
source: test
scenario:
  duration: 1 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.3 s, force: 2 N, duration: 0.1 s}
campaign:
  samples: 5
  sampler: random
  seed: 11
  vary:
    vehicle.chassis.mass: {normal: {std: 5 %}}
    parameters.sensors.gyro_bias: {normal: {mean: 0 deg/s, std: 0.5 deg/s}}
    push.force: {uniform: {low: 0.5 N, high: 6 N}}
    seed: {integers: {low: 1, high: 1000}}
  pass_probability: 0.5
requirements:
  - id: upright
    text: The vehicle does not fall.
    no_event: {signal: plant.fallen}
"""


def _results(tmp_path, monkeypatch, text, reuse: bool) -> bytes:
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    monkeypatch.setenv(pool.REUSE_ENV, "1" if reuse else "0")
    path = tmp_path / "file.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    pool.clear()
    main([str(path), "--out", str(out), "--keep-logs", "all", "--jobs", "1"])
    return (out / "results.json").read_bytes()


@pytest.mark.parametrize("text", [SWEEP, CAMPAIGN], ids=["sweep", "campaign"])
def test_reused_instances_give_the_results_of_new_ones_byte_for_byte(tmp_path, monkeypatch,
                                                                     text):
    fresh = _results(tmp_path, monkeypatch, text, reuse=False)
    assert not pool.kept()                   # reuse off: nothing was kept
    reused = _results(tmp_path, monkeypatch, text, reuse=True)
    assert set(pool.kept()) == {"scenario", "sensors", "controller", "plant"}
    assert reused == fresh
    pool.clear()


def test_sweep_point_after_a_failed_one_matches_the_same_point_before_it(tmp_path,
                                                                         monkeypatch):
    res = json.loads(_results(tmp_path, monkeypatch, SWEEP, reuse=True))
    pool.clear()
    points = res["sweep"]["points"]
    assert [p["status"] for p in points] == ["completed", "error", "completed", "completed"]
    first, third = points[0], points[2]
    # the same values before and after the failure: the same run, log content included
    assert [r["margin"] for r in first["requirements"]] == \
        [r["margin"] for r in third["requirements"]]
    assert first["log_sha256_without_wallclock"] == third["log_sha256_without_wallclock"]
    # and another value is another run (the comparison can tell runs apart)
    assert points[3]["log_sha256_without_wallclock"] != first["log_sha256_without_wallclock"]


def test_a_failed_instance_is_freed_and_the_others_reset(tmp_path):
    scenario = Scenario(duration=0.5, seed=3)
    new = simulate(scenario)                 # outside reusing(): new instances, none kept
    assert not pool.kept()
    pool.clear()
    with pool.reusing():
        first = simulate(scenario)
        kept = {name: insts[0] for name, insts in pool.kept().items()}
        assert set(kept) == {"scenario", "sensors", "controller", "plant"}
        failed = simulate(scenario, parameters={"plant.max_step": "1e-10 s"})
        assert str(failed.status) == "error"
        assert any(ev.component == "plant" and ev.kind == "error" for ev in failed.events)
        after = pool.kept()
        assert "plant" not in after          # the plant in error state was freed...
        for name in ("scenario", "sensors", "controller"):   # ...the others came back
            assert after[name] == [kept[name]]
        again = simulate(scenario)           # a new plant, the other three reset
        assert pool.kept()["controller"] == [kept["controller"]]
        assert pool.kept()["plant"][0] is not kept["plant"]
    for run in (first, again):
        assert str(run.status) == str(new.status)
        assert set(run.signals) == set(new.signals)
        for name, sig in new.signals.items():
            assert np.array_equal(run.signals[name].values, sig.values), name
    pool.clear()



def _renamed_maker(ssp_in, ssp_out):
    """The SSP with every FMU's ``generationTool`` replaced: the same FMUs as made by another
    tool (the test FMUs under tests/fmus refuse fmi2Reset, so they could never be kept)."""
    import io
    import zipfile

    from verifier.fmubuild.identity import GENERATION_TOOL

    def rewrite(data, fn):
        out = io.BytesIO()
        with zipfile.ZipFile(io.BytesIO(data)) as zin, \
                zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                zout.writestr(info, fn(info.filename, zin.read(info)))
        return out.getvalue()

    def fmu(name, body):
        if name != "modelDescription.xml":
            return body
        assert GENERATION_TOOL.encode() in body
        return body.replace(GENERATION_TOOL.encode(), b"Another Tool 1.0")

    ssp_out.write_bytes(rewrite(ssp_in.read_bytes(), lambda name, body: rewrite(
        body, fmu) if name.endswith(".fmu") else body))
    return ssp_out


def test_an_fmu_of_another_tool_is_kept_only_when_asked_for(tmp_path, monkeypatch):
    """Many exported FMUs reset incompletely: by default only this package's FMUs are kept;
    ``VERIFIER_REUSE_FMUS=all`` keeps the others too, and their runs equal new instances'."""
    from verifier.system.closed_loop import default_ssp

    ssp = _renamed_maker(default_ssp(), tmp_path / "another_tool.ssp")
    scenario = Scenario(duration=0.5, seed=3)
    runs = {}
    for mode in ("", "all"):
        monkeypatch.setenv(pool.REUSE_ENV, mode)
        pool.clear()
        with pool.reusing():
            runs[mode] = [simulate(scenario, ssp=ssp) for _ in range(2)]
            kept = set(pool.kept())
        assert kept == ({"scenario", "sensors", "controller", "plant"} if mode else set())
    pool.clear()
    first = runs[""][0].signals
    for run in runs[""][1:] + runs["all"]:
        assert set(run.signals) == set(first)
        for name, sig in first.items():
            assert np.array_equal(run.signals[name].values, sig.values), name


def test_threads_keep_their_own_instances(tmp_path):
    """Two threads running samples at once (a worker with several threads) never share a kept
    instance: each run equals a run on new instances."""
    import threading

    scenario = Scenario(duration=0.3, seed=5)
    new = simulate(scenario)
    pool.clear()
    runs, errors = [], []

    def worker():
        try:
            with pool.reusing():
                for _ in range(3):
                    runs.append(simulate(scenario))
        except BaseException as exc:   # reported by the assertion below
            errors.append(exc)

    threads = [threading.Thread(target=worker) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    kept = pool.kept()
    assert not errors and len(runs) == 6
    assert all(len(kept[name]) == 2 for name in ("scenario", "sensors", "controller", "plant"))
    with pool.reusing():                     # the next thread's first run frees the kept
        simulate(scenario)                   # instances of the threads that ended
    assert all(len(insts) == 1 for insts in pool.kept().values())
    pool.clear()
    for run in runs:
        for name, sig in new.signals.items():
            assert np.array_equal(run.signals[name].values, sig.values), name
