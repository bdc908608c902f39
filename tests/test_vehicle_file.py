"""Vehicle files: the shipped one loads with the paper's values; bad ones fail with file:line."""

import math
import subprocess
import sys
from importlib import resources

import pytest

from verifier.errors import InputError
from verifier.vehicle import load_vehicle

NOMINAL = resources.files("verifier").joinpath("data", "vehicle.yaml").read_text()


def test_nominal_values(vehicle):
    assert vehicle.r_w == pytest.approx(0.032)
    assert vehicle.I_w == pytest.approx(2.787e-5)
    assert vehicle.torque_max_motor == pytest.approx(8.5e-3 * 9.80665)
    assert vehicle.wheel_speed_max == pytest.approx(110 * 2 * math.pi / 60)
    assert vehicle.encoder_resolution == pytest.approx(2 * math.pi / 48)
    assert vehicle.gyro_sensitivity == pytest.approx(131 * 180 / math.pi)
    assert vehicle.accel_sensitivity == pytest.approx(16384 / 9.80665)
    assert vehicle.gyro_natural_frequency == pytest.approx(27e3)
    assert vehicle.tau_m == pytest.approx(5e-3)


def _write(tmp_path, text, name="bad.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _replace(old, new):
    assert old in NOMINAL
    return NOMINAL.replace(old, new)


def _line_of(text, needle):
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


BAD = [
    ("missing unit", "mass: 0.5 kg ", "mass: 0.5 ", "chassis.mass", "missing unit"),
    ("wrong dimension", "radius: 32 mm", "radius: 32 kg", "wheel.radius", "wrong dimension"),
    ("unknown key", "inertia: 0.0029 kg*m^2", "inertai: 0.0029 kg*m^2", "chassis.inertai",
     "did you mean 'inertia'"),
    ("negative mass", "mass: 0.064 kg", "mass: -0.064 kg", "wheel.mass", "must not be negative"),
    ("unknown unit", "gravity: 9.81 m/s^2", "gravity: 9.81 blorps/s^2", "environment.gravity",
     "unit"),
    # the hifi: section of the validation plant
    ("hifi wrong dimension", "supply_voltage: 6 V", "supply_voltage: 6 A", "hifi.supply_voltage",
     "wrong dimension"),
    ("hifi unknown key", "backlash: 1 deg", "backlsh: 1 deg", "hifi.backlsh",
     "did you mean 'backlash'"),
    ("hifi sliding above sticking", "mu_dynamic: 0.7", "mu_dynamic: 1.2", "hifi.mu_dynamic",
     "must not exceed mu_static"),
    ("hifi negative", "rotor_inertia: 1.0e-7 kg*m^2", "rotor_inertia: -1.0e-7 kg*m^2",
     "hifi.rotor_inertia", "must not be negative"),
]


@pytest.mark.parametrize("label,old,new,key,words", BAD, ids=[b[0] for b in BAD])
def test_bad_vehicle_file_names_file_line_key(tmp_path, label, old, new, key, words):
    text = _replace(old, new)
    path = _write(tmp_path, text)
    with pytest.raises(InputError) as info:
        load_vehicle(path)
    err = info.value
    assert err.file == str(path)
    assert err.line == _line_of(text, new.strip())
    assert err.field == key
    assert words in str(err)


def test_missing_key_and_syntax_error(tmp_path):
    text = "\n".join(l for l in NOMINAL.splitlines() if "com_distance" not in l)
    with pytest.raises(InputError, match="chassis.com_distance"):
        load_vehicle(_write(tmp_path, text))
    with pytest.raises(InputError, match="YAML syntax") as info:
        load_vehicle(_write(tmp_path, "chassis:\n  mass: [0.5 kg\n"))
    assert info.value.line is not None


def test_cli_bad_vehicle_exit_2_one_line_no_traceback(tmp_path):
    text = _replace("mass: 0.5 kg ", "mass: -0.5 kg ")
    path = _write(tmp_path, text)
    proc = subprocess.run([sys.executable, "-m", "verifier.cli", "design", "--vehicle", str(path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert f"{path}:{_line_of(text, 'mass: -0.5 kg')}: chassis.mass: must be positive" in lines[0]
    assert "Traceback" not in proc.stderr


def test_hifi_section_values_and_optional(tmp_path, vehicle):
    hf = vehicle.hifi
    assert hf.supply_voltage == 6.0 and hf.resistance == 37.49
    assert hf.backlash == pytest.approx(math.radians(1.0))
    assert hf.inductance == pytest.approx(1.5e-3)
    # a vehicle file without hifi: is valid (PlantHiFi then takes the nominal section's values)
    from verifier.vehicle import hifi_parameters
    text = NOMINAL[:NOMINAL.index("# High-fidelity validation plant")]
    v = load_vehicle(_write(tmp_path, text, "plain.yaml"))
    assert v.hifi is None and hifi_parameters(v) == hf
    # a section without one of its keys names it
    with pytest.raises(InputError, match="hifi.gear_damping"):
        load_vehicle(_write(tmp_path, NOMINAL.replace("  gear_damping: 0.02 N*m*s/rad", ""),
                            "short.yaml"))
