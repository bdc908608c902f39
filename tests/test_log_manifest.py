"""The run manifest: the master writes one versioned record of what the run was, and the
audit reads it back by name; logs written before the version are read the same way."""

from __future__ import annotations

from pathlib import Path

from verifier.log import read_log
from verifier.log.manifest import MANIFEST_VERSION, RunManifest
from verifier.master import simulate
from verifier.requirements.run_audit import ABS_TOL, REL_TOL, same

DATA = Path(__file__).parent / "data"


def test_a_new_log_carries_the_versioned_manifest_of_its_scenario(tmp_path):
    log = tmp_path / "run.mcap"
    simulate(DATA / "old_log_scenario.yaml", log=log, record=False)
    m = RunManifest.from_metadata(read_log(log).metadata)
    assert m.version == MANIFEST_VERSION
    # what tests/data/old_log_scenario.yaml says: 0.2 s from 0 at the default 1 ms step,
    # seed 7, the default Gauss-Seidel scheme
    assert (m.start_s, m.stop_s, m.step_s, m.steps, m.seed) == (0.0, 0.2, 0.001, 200, 7)
    assert m.scheme == "gauss-seidel"
    assert m.scenario_text == (DATA / "old_log_scenario.yaml").read_text()
    assert m.scenario_file == "old_log_scenario.yaml"
    assert set(m.components) == {"plant", "sensors", "controller", "scenario"}
    assert m.parameters["sensors.seed"] == "7"
    # the records round-trip: the manifest written is the manifest read
    again = RunManifest.from_metadata(dict(m.records()))
    assert again == m


def test_a_log_written_before_the_version_is_read_by_name():
    m = RunManifest.from_metadata(read_log(DATA / "old_log_json.mcap").metadata)
    assert m.version is None
    assert m.scenario_text.startswith("# The scenario of tests/data/old_log_json.mcap")
    assert (m.step_s, m.stop_s, m.steps) == (0.001, 0.2, 200)
    assert m.parameters["scenario.push_amplitude"] == "2.0"   # push force 2 N


def test_a_log_without_records_says_so_instead_of_guessing():
    m = RunManifest.from_metadata({"scenario": {"yaml": "scenario:\n  duration: 1 s\n"},
                                   "run": {"step_s": "1 ms"}})
    assert m.scenario_text is None          # only the key 'text' holds the scenario
    assert m.step_s is None and m.unreadable == {"step_s": "1 ms"}
    assert m.parameters is None and m.version is None


def test_one_comparator_integers_exact_reals_within_the_tolerance():
    assert REL_TOL == 1e-9 and ABS_TOL == 1e-15
    assert not same(10_000_000_000, 10_000_000_001)   # seeds: a float compare would pass
    assert same(True, 1) and not same(False, 1)        # an FMI Boolean against a flag
    assert same(0.1 + 0.2, 0.3)                         # 5.6e-17 apart
    assert not same(1.0, 1.0 + 2e-9)
    assert same(0.0, -1e-16) and not same(0.0, 1e-14)
    assert same("gauss-seidel", "gauss-seidel") and not same("jacobi", "gauss-seidel")
    assert same({"x_t": 0.1}, {"x_t": 0.1, "theta": 0.0}, fill=0.0)
    assert not same({"x_t": 0.1}, {"x_t": 0.1, "theta": 0.0})
