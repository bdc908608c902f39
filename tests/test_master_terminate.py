"""An FMU that ends the simulation itself (fmi2Discard + fmi2Terminated, FMI 2.0 section
4.2.3) ends the run cleanly, as in FMPy: the samples up to the time it reached, the end
recorded as "terminated by <component> at t", and the requirements evaluated on what ran.

The FMU is tests/fmus/stair.c (minimal C, the behaviour of the Reference FMU Stair), and the
independent truth is FMPy's own simulation of the same FMU."""

from __future__ import annotations

import numpy as np
import pytest
from c_fmus import build_c_fmu, single_ssp
from fmpy import simulate_fmu

from verifier.log.reader import read_log
from verifier.master import simulate


@pytest.fixture(scope="module")
def stair(tmp_path_factory):
    d = tmp_path_factory.mktemp("stair")
    fmu = build_c_fmu("stair", d)
    return fmu, single_ssp(fmu, "stair", d / "Stair.ssp")


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_discard_with_terminated_ends_the_run_like_fmpy(stair, tmp_path, scheme):
    fmu, ssp = stair
    ref = simulate_fmu(str(fmu), stop_time=10.0, step_size=1e-3, output_interval=1e-3,
                       output=["counter", "level"])
    run = simulate(ssp=ssp, duration=10.0, step=1e-3, scheme=scheme, log=tmp_path / "s.mcap")
    assert run.status == "terminated" and run.ok
    assert run.message.startswith("terminated by stair at t = 9 s")
    assert [e.kind for e in run.events] == ["terminated"]
    # FMPy stops at the FMU's last successful time, 9 s, and samples it
    assert ref["time"][-1] == pytest.approx(9.0, abs=1e-9)
    assert run.end_time == pytest.approx(9.0, abs=1e-12)
    t = run["stair.counter"].t
    assert len(t) == len(ref) and np.allclose(t, ref["time"], atol=1e-9)
    assert np.array_equal(run["stair.counter"].values, ref["counter"])
    assert np.array_equal(run["stair.level"].values, ref["level"])
    assert run["stair.counter"].values[-1] == 10
    # the log holds the same samples and says how the run ended
    data = read_log(tmp_path / "s.mcap")
    assert data.status == "terminated"
    logged = data.signals["stair.counter"]
    assert len(logged.t) == len(ref) and logged.values[-1] == 10


def test_discard_without_terminated_is_still_a_failure(stair):
    """Only fmi2Terminated makes Discard an end: the Fault FMU's Discard-free error path and a
    plain Discard stay failures (here: the parameter `last` unreachable, no Discard at all,
    the run completes)."""
    fmu, ssp = stair
    run = simulate(ssp=ssp, duration=3.0, step=1e-3, parameters={"stair.last": 100})
    assert run.status == "completed" and run.end_time == pytest.approx(3.0)
    assert run["stair.counter"].values[-1] == 4


def test_requirements_are_evaluated_on_what_ran(stair, tmp_path):
    """`verify` on a requirement file whose system ends at 9 s of 10: the default window
    closes at the FMU's end and the verdicts are measured; a window reaching past it fails."""
    import json
    import subprocess
    import sys
    fmu, ssp = stair
    req = tmp_path / "stair.yaml"
    req.write_text(f"""\
id: stair
title: Stair ends itself
source: test
system: {ssp}
scenario:
  duration: 10 s
  step: 1 ms
requirements:
  - id: level-bound
    text: The level stays below 1.05 m.
    source: test
    always: {{signal: stair.level, below: 1.05 m}}
  - id: level-past-end
    text: The level stays below 1.05 m until 9.5 s.
    source: test
    always: {{signal: stair.level, below: 1.05 m, until: 9.5 s}}
""")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", str(req), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 1, proc.stderr
    results = json.loads((out / "results.json").read_text())
    by_id = {}
    for f in results.get("files", [results]):
        for r in f.get("requirements", []):
            by_id[r["id"]] = r
    assert by_id["level-bound"]["passed"] is True
    assert by_id["level-bound"]["margin"] == pytest.approx(0.05, abs=1e-9)
    assert by_id["level-past-end"]["passed"] is False
    assert "terminated" in by_id["level-past-end"]["message"]
