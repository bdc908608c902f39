"""verify compare / plot / export on real closed-loop logs: a baseline, the same run with
the push 10 ms later, and the baseline again."""

import csv
import json

import numpy as np
import pytest

import verifier
from verifier.cli import main
from verifier.log import read_log

SCENARIO = {"duration": "0.6 s", "seed": 1, "setpoint": {"kind": "constant", "value": "0 m"},
            "push": {"time": "0.2 s", "force": "2 N", "duration": "0.1 s"}}


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    verifier.simulate(SCENARIO, log=d / "base.mcap")
    later = {**SCENARIO, "push": {**SCENARIO["push"], "time": "0.21 s"}}
    verifier.simulate(later, log=d / "later.mcap")
    return d


def _compare(logs, tmp_path, *args):
    out = tmp_path / "cmp"
    rc = main(["compare", str(logs / "base.mcap"), str(logs / "later.mcap"), "--out", str(out),
               *args])
    return rc, json.loads((out / "compare.json").read_text()), out


def test_margin_is_the_tolerance_minus_the_largest_difference(logs, tmp_path):
    rc, res, out = _compare(logs, tmp_path, "--signals", "plant.theta",
                            "--abs-tol", "plant.theta=0.5 deg")
    b, r = read_log(logs / "base.mcap")["plant.theta"], read_log(logs / "later.mcap")["plant.theta"]
    assert np.array_equal(b.t, r.t)
    d = np.abs(r.values - b.values)                       # same grid, no time tolerance
    [sig] = res["signals"]
    assert sig["max_difference"] == pytest.approx(d.max(), rel=1e-12)
    assert sig["margin"] == pytest.approx(np.radians(0.5) - d.max(), rel=1e-9)
    assert sig["worst_time"] == pytest.approx(b.t[np.argmax(d)])
    assert rc == (0 if sig["margin"] >= 0 else 1) and sig["passed"] == (rc == 0)
    assert (out / "plant.theta.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "plant.theta" in (out / "report.md").read_text()


def test_the_time_tolerance_absorbs_the_shifted_push(logs, tmp_path):
    _, exact, _ = _compare(logs, tmp_path, "--signals", "plant.x_t,plant.theta")
    _, shifted, _ = _compare(logs, tmp_path, "--signals", "plant.x_t,plant.theta",
                             "--time-tol", "10 ms")
    for a, b in zip(sorted(exact["signals"], key=lambda s: s["name"]),
                    sorted(shifted["signals"], key=lambda s: s["name"])):
        assert a["name"] == b["name"] and b["max_difference"] < a["max_difference"] / 5


def test_a_run_equals_itself(logs, tmp_path):
    out = tmp_path / "same"
    assert main(["compare", str(logs / "base.mcap"), str(logs / "base.mcap"),
                 "--out", str(out)]) == 0
    res = json.loads((out / "compare.json").read_text())
    assert len(res["signals"]) > 20 and all(s["max_difference"] == 0 for s in res["signals"])


@pytest.mark.parametrize("args, needle", [
    (["--signals", "plant.tehta"], "did you mean 'plant.theta'"),
    (["--time-tol", "3 kg"], "--time-tol: wrong dimension"),
    (["--abs-tol", "3 parsec/kg"], "matches no compared signal"),
    (["--rel-tol", "lots"], "--rel-tol: expected a fraction"),
])
def test_bad_compare_input_is_one_line_exit_2(logs, tmp_path, capsys, args, needle):
    rc = main(["compare", str(logs / "base.mcap"), str(logs / "later.mcap"),
               "--out", str(tmp_path / "x"), *args])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1, err


def test_plot_writes_a_figure(logs, tmp_path, capsys):
    fig = tmp_path / "f.png"
    assert main(["plot", str(logs / "base.mcap"), "plant.theta", "plant.x_t",
                 "controller.torque_cmd", "-o", str(fig)]) == 0
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and fig.stat().st_size > 10_000
    assert main(["plot", str(logs / "base.mcap"), "plant.thta", "-o", str(fig)]) == 2
    assert main(["plot", str(logs / "base.mcap"), "plant.theta", "-o",
                 str(tmp_path / "f.txt")]) == 2


def test_export_csv_reads_back_bit_exact(logs, tmp_path):
    out = tmp_path / "run.csv"
    assert main(["export", str(logs / "base.mcap"), "--csv", str(out),
                 "--signals", "plant.theta,plant.fallen,sensors.gyro_raw"]) == 0
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["time [s]", "plant.theta [rad]", "plant.fallen [1]",
                       "sensors.gyro_raw [1]"]
    log = read_log(logs / "base.mcap")
    data = np.array(rows[1:], dtype=float)
    assert np.array_equal(data[:, 0], log["plant.theta"].t)
    assert np.array_equal(data[:, 1], log["plant.theta"].values)        # bit-exact
    assert np.array_equal(data[:, 3], log["sensors.gyro_raw"].values)
