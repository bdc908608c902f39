"""``verify design --format json`` carries the documented keys with the paper's numbers."""

import json
import subprocess
import sys

import pytest


def _design_json(*args):
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", "design", "--format", "json", *args],
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout)


def test_json_keys_and_values():
    d = _design_json()
    for key in ("open_loop_poles", "transfer_function", "controllable", "observable", "lqr",
                "placement", "kalman", "discrete"):
        assert key in d
    assert set(d["transfer_function"]) >= {"num", "den"}
    assert set(d["lqr"]) >= {"Q", "R", "K", "closed_loop_poles"}
    assert set(d["discrete"]) >= {"period", "K", "L", "closed_loop_poles"}
    assert d["controllable"] is True and d["observable"] is True
    assert d["lqr"]["K"] == pytest.approx([-0.7650, -0.6428, -0.3304, -0.1098], rel=5e-3)
    # complex numbers as [re, im]
    assert all(len(p) == 2 for p in d["open_loop_poles"])
    assert max(abs(complex(*p)) for p in d["discrete"]["closed_loop_poles"]) < 1
    assert d["discrete"]["period"] == pytest.approx(1e-3)


def test_period_option():
    assert _design_json("--period", "2 ms")["discrete"]["period"] == pytest.approx(2e-3)


def test_text_format_runs():
    out = subprocess.run([sys.executable, "-m", "verifier.cli", "design"], capture_output=True,
                         text=True, check=True).stdout
    assert "-0.7650" in out and "stable" in out


def _run(*args):
    return subprocess.run([sys.executable, "-m", "verifier.cli", *args], capture_output=True,
                          text=True)


@pytest.mark.parametrize("args,needle", [
    (("design", "--period", "10 s"), "the controller design fails"),
    (("design", "--period", "3 kg"), "--period: wrong dimension"),
    (("design", "--period", "0 s"), "--period: must be positive"),
    (("design", "--vehicle", "no/such/file.yaml"), "no/such/file.yaml: cannot read file"),
])
def test_bad_design_options_are_one_line_errors(args, needle):
    proc = _run(*args)
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert needle in proc.stderr and "Traceback" not in proc.stderr


def test_output_folder_that_is_a_file_is_a_one_line_error(tmp_path):
    target = tmp_path / "taken"
    target.write_text("")
    proc = _run("build", "--out", str(target / "sub"), "--only", "Scenario")
    assert proc.returncode == 2
    assert proc.stderr.strip() == f"error: {target / 'sub'}: Not a directory"


def test_undamped_vehicle_still_designs(tmp_path):
    # b_w = 0 gives a double open-loop pole at 0; Ackermann's formula still places the poles
    from importlib import resources
    text = resources.files("verifier").joinpath("data", "vehicle.yaml").read_text()
    path = tmp_path / "undamped.yaml"
    path.write_text(text.replace("ground_damping: 0.01 N*m*s/rad", "ground_damping: 0 N*m*s/rad"))
    d = _design_json("--vehicle", str(path))
    import numpy as np
    from verifier.design import design_controller
    from verifier.vehicle import load_vehicle
    des = design_controller(load_vehicle(path))
    closed = np.linalg.eigvals(des.A - des.B[:, :1] @ np.array([d["placement"]["K"]]))
    assert np.sort(closed.real) == pytest.approx(
        sorted([-80.0 if p.real > 0 else p.real for p in np.linalg.eigvals(des.A)]), abs=1e-6)


def test_design_inputs_as_options_with_units():
    """Bryson's rule by hand: q_1 = (1/4) / x_1,max^2, R = 1 / u_max^2 (section V-B)."""
    d = _design_json("--x-max", "2 cm, 20 deg, 1.51 cm/s, 1 rpm", "--u-max", "30 mN*m")
    Q = d["lqr"]["Q"]
    assert Q[0][0] == pytest.approx(0.25 / 0.02 ** 2, rel=1e-9)          # 625, was 2500
    assert Q[1][1] == pytest.approx(0.25 / (20 * 3.141592653589793 / 180) ** 2, rel=1e-9)
    R = d["lqr"]["R"]
    assert (R[0][0] if isinstance(R, list) else R) == pytest.approx(1 / 0.03 ** 2, rel=1e-9)
    # the same limits written in other units give the same design
    other = _design_json("--x-max", "20 mm, 0.349065850398866 rad, 0.0151 m/s, 6 deg/s",
                         "--u-max", "0.03 N*m")
    assert other["lqr"]["K"] == pytest.approx(d["lqr"]["K"], rel=1e-9)


@pytest.mark.parametrize("args,needle", [
    (("design", "--x-max", "2 cm, 20 deg"), "--x-max: expected a list of 4 quantities"),
    (("design", "--u-max", "3 kg"), "--u-max: wrong dimension"),
    (("design", "--R-v", "1e-10 m^2/s, 1e-4 rad^2/s, 1e-2 m^2/s^3, -1 rad^2/s^3"),
     "--R-v: every entry must be positive"),
    (("design", "--placement-pole", "80 1/s"), "--placement-pole: must be negative"),
])
def test_bad_design_input_options_name_the_option(args, needle):
    proc = _run(*args)
    assert proc.returncode == 2 and needle in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_version_is_the_installed_distributions():
    from importlib.metadata import version
    proc = _run("--version")
    assert proc.returncode == 0
    assert proc.stdout.strip() == f"verify (balance-verifier) {version('balance-verifier')}"
