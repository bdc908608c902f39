"""Logs written before the protobuf encoding stay readable.

``tests/data/old_log_json.mcap`` was written by the JSON-encoding writer of the previous
version (JSON messages with a JSON Schema per channel) for
``tests/data/old_log_scenario.yaml``. Its messages are decoded here independently (the
``mcap`` reader and ``json``), and the same scenario run today must give the same signals,
time stamps, units and descriptions. The values are the same bit for bit where the model did
not change since: the scenario's outputs everywhere, and every signal at t0. The Sensors FMU
now commits its sample 0 instead of taking it again at the first step (the reading at t1 no
longer repeats the noise of t0), so from t1 on the noisy readings, and the closed loop they
feed, are another draw of the same model.

The controller's gains and estimator matrices come from the LQG design, whose Riccati solution
differs across CPUs in its last ~1e-10 (LAPACK picks other kernels on another instruction
set), so the run today takes the old log's design values as overrides: the comparison is then
of the FMUs and the master, bit for bit on any machine, and the design values themselves are
compared to 1e-8.
"""

from __future__ import annotations

import io
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from verifier.log import read_log
from verifier.master import simulate
from verifier.system.closed_loop import default_ssp
from verifier.system.variables import read_variables

DATA = Path(__file__).parent / "data"
OLD = DATA / "old_log_json.mcap"


def test_old_json_log_reads_as_its_messages():
    with open(OLD, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        msgs = {}
        for _, channel, message in reader.iter_messages():
            msgs.setdefault(channel.topic, []).append(json.loads(message.data))
    d = read_log(OLD)
    assert d.status == "completed" and not d.truncated
    plant = msgs["/plant"]
    assert len(plant) == 201
    for key in ("theta", "x_t", "fallen"):
        got = d[f"plant.{key}"].values
        np.testing.assert_array_equal(got, [m[key] for m in plant])
    np.testing.assert_array_equal(d["plant.theta"].t, [m["t"] for m in plant])
    assert d["plant.theta"].unit == "rad"
    assert d["sensors.gyro_raw"].values.dtype == np.int64


def test_old_and_new_logs_of_one_scenario_hold_the_same_values(tmp_path):
    old = read_log(OLD)
    new_path = tmp_path / "new.mcap"
    fmu = zipfile.ZipFile(default_ssp()).read("resources/Controller.fmu")
    md = zipfile.ZipFile(io.BytesIO(fmu)).read("modelDescription.xml")
    units = {n: v.unit for n, v in read_variables(md).items()}
    designed = {k: f"{v} {units[k.split('.', 1)[1]] or ''}".strip()
                for k, v in old.metadata["parameters"].items()
                if k.startswith(("controller.K_", "controller.M_", "controller.L_"))}
    assert len(designed) >= 16
    fresh = read_log(_run(tmp_path / "fresh.mcap"))
    for key in designed:
        assert float(fresh.metadata["parameters"][key]) == pytest.approx(
            float(old.metadata["parameters"][key]), rel=1e-8), key
    new = read_log(_run(new_path, parameters=designed))
    assert set(new.signals) == set(old.signals)
    unchanged = {"scenario.x_ref", "scenario.push_force", "plant.push_force", "controller.x_ref"}
    for name, sig in old.signals.items():
        if name in unchanged:
            assert new[name].values.tobytes() == sig.values.tobytes(), name
        assert new[name].values[:1].tobytes() == sig.values[:1].tobytes(), name
        assert new[name].t.tobytes() == sig.t.tobytes()
        assert new[name].unit == sig.unit and new[name].description == sig.description
    assert new.metadata["parameters"] == old.metadata["parameters"]
    assert new.metadata["scenario"]["parsed"] == old.metadata["scenario"]["parsed"]


def _run(path, **kw):
    simulate(DATA / "old_log_scenario.yaml", log=path, record=False, **kw)
    return path


def test_verify_log_accepts_an_old_log(tmp_path):
    req = tmp_path / "upright.yaml"
    scenario = (DATA / "old_log_scenario.yaml").read_text()
    req.write_text("id: upright\ntitle: upright\nsource: test\n" + scenario[scenario.index(
        "scenario:"):] + "requirements:\n  - id: upright\n    text: does not fall\n"
        "    source: test\n    always: {signal: plant.theta, abs: true, below: 30 deg}\n")
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", str(req), "--log", str(OLD),
                         "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert cp.returncode == 0, cp.stdout + cp.stderr
