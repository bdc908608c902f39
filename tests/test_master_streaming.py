"""Memory of a run does not grow with its length when only a log is wanted: ``record=False``
keeps no per-step arrays (the log streams to disk), ``verify simulate`` runs that way, and a
recorded run too long to hold in memory is refused before anything is allocated."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from test_master_toyfmu import toy_ssp
from verifier.commands import simulate as simulate_command
from verifier.errors import InputError
from verifier.log import read_log
from verifier.master import simulate
from verifier.scenario import Scenario

LOOP = [("plant", "y", "ctrl", "u"), ("ctrl", "y", "plant", "u")]


@pytest.fixture(scope="module")
def loop_ssp(tmp_path_factory):
    return toy_ssp(tmp_path_factory.mktemp("stream"), {"plant": "integrator", "ctrl": "sampled"},
                   LOOP, parameters={"plant.x0": 1.0, "ctrl.k": -20.0})


def test_record_false_keeps_no_per_step_arrays(loop_ssp, tmp_path):
    kept = simulate(Scenario(duration=0.3), ssp=loop_ssp)
    r = simulate(Scenario(duration=0.3), ssp=loop_ssp, log=tmp_path / "s.mcap", record=False)
    assert r.status == "completed" and r.steps == 300
    assert r.signals == {}
    # the log holds every point all the same
    log = read_log(tmp_path / "s.mcap")
    np.testing.assert_array_equal(log["plant.y"].values, kept["plant.y"].values)


def test_verify_simulate_streams(monkeypatch, tmp_path):
    seen = {}

    def fake(scenario, **kwargs):
        seen.update(kwargs)
        raise SystemExit(0)

    monkeypatch.setattr("verifier.master.simulate", fake)
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 1 s\n")
    parser = argparse.ArgumentParser()
    simulate_command.add_arguments(parser)
    with pytest.raises(SystemExit):
        simulate_command.run(parser.parse_args([str(scen), "--log", str(tmp_path / "x.mcap")]))
    assert seen["record"] is False


def test_recorded_run_too_long_for_memory_is_refused(loop_ssp, tmp_path):
    log = tmp_path / "never.mcap"
    with pytest.raises(InputError, match=r"GiB; run with record=False"):
        simulate(Scenario(duration=5e3, step=1e-4), ssp=loop_ssp, log=log)
    assert not log.exists()
