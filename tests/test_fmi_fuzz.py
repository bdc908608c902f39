"""FMI call-sequence fuzzing: each FMU is driven through random legal and illegal call
sequences (fixed seeds) and every status is checked against the FMI 2.0 co-simulation state
machine (the oracle in fmi_fuzz_driver.py, written from the standard's table, not from the
glue). Each batch runs in a child process, so an FMU crash fails the test with the batch's
seed instead of killing the session.

The error state: FMI 2.0 (section 2.1.3) says after fmi2Error "the simulation cannot be
continued with this FMU instance" (fmi2SetFMUstate, fmi2Reset or fmi2FreeInstance); its
co-simulation calling-sequence table (section 4.2.4) allows in the state *error* the getters
(values for debugging), the FMU-state functions, fmi2SetDebugLogging, fmi2Reset and
fmi2FreeInstance - and not fmi2GetXXXStatus, which it allows in *terminated*. The glue moves to
a terminated instance after fmi2Error, as the Reference FMUs do, and refuses there what the
table refuses in error; the oracle models the table."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

from fmi_fuzz_driver import ERROR, OK, SC, STATUS, Batch
from test_fmu_support import built_fmus

DRIVER = Path(__file__).with_name("fmi_fuzz_driver.py")
# one child process per FMU (its start-up, importing fmpy, is most of a batch's cost)
BATCHES = [(name, 15) for name in ("Plant", "PlantHiFi", "Sensors", "Controller", "Scenario")]
SEQUENCES, CALLS = 80, 40


@pytest.mark.parametrize("name, seed", BATCHES, ids=[f"{n}-{s}" for n, s in BATCHES])
def test_random_call_sequences_follow_the_fmi2_state_machine(name, seed):
    fmu = built_fmus()[0][name]
    cp = subprocess.run([sys.executable, str(DRIVER), str(fmu), str(seed), str(SEQUENCES),
                         str(CALLS)], capture_output=True, text=True, timeout=300)
    assert cp.returncode == 0, (f"batch {name} seed {seed} ended with code {cp.returncode} "
                                f"(negative: killed by that signal)\n{cp.stderr[-2000:]}")
    out = json.loads(cp.stdout.strip().splitlines()[-1])
    assert out["calls"] > SEQUENCES * CALLS * 0.9
    assert out["mismatches"] == [], json.dumps(out["mismatches"][:5], indent=1)
    # the sequences went deep: every state of the machine was reached, errors included
    assert set(out["states"]) >= {"instantiated", "initializationMode", "stepComplete",
                                  "terminated", "error"}, out["states"]


def test_the_oracle_flags_a_wrong_status():
    """The check can fail: a doStep answered fmi2OK while instantiated, or an fmi2Error
    where the standard allows the call, is recorded."""
    batch = Batch(Path("unused.fmu"), random.Random(0))
    batch.seq, batch.log, batch.state = 0, [], "instantiated"
    batch.check("fmi2DoStep", {SC}, OK)
    assert batch.mismatches[-1]["expected"] == ["Error"] and batch.state == "instantiated"
    batch.state = SC
    batch.check("fmi2DoStep", {SC}, ERROR)
    assert batch.mismatches[-1]["expected"] == ["OK"] and batch.state == "error"
    assert len(batch.mismatches) == 2


def test_the_oracle_refuses_status_functions_in_the_error_state():
    """FMI 2.0's table: fmi2GetXXXStatus in terminated, not in error - an FMU answering
    fmi2OK there is flagged."""
    batch = Batch(Path("unused.fmu"), random.Random(0))
    batch.seq, batch.log = 0, []
    batch.state = "terminated"
    batch.check("fmi2GetRealStatus", STATUS, OK)
    assert batch.mismatches == []
    batch.state = "error"
    batch.check("fmi2GetRealStatus", STATUS, OK)
    assert batch.mismatches[-1]["expected"] == ["Error"]
