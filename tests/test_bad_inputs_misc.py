"""Bad inputs found by sweeping the CLI: each is one line and exit 2, never a hang."""

import subprocess
import sys

import pytest

from verifier.errors import InputError
from verifier.scenario import scenario_from_text
from verifier.units import UnitParseError, parse_quantity
from verifier.yamlfile import load_yaml_text


def _verify(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "verifier.cli", *args], capture_output=True,
                          text=True, timeout=timeout)


def test_nested_yaml_aliases_are_shared_and_bounded():
    # nine levels of nine aliases: 9^9 strings if every alias were copied
    levels = "abcdefghi"
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x"]']
    for prev, cur in zip(levels, levels[1:]):
        lines.append(f"{cur}: &{cur} [" + ",".join([f"*{prev}"] * 9) + "]")
    # shared while composing, but 9^9 values once expanded: refused by the expansion budget
    # (a validator or a message would expand it) at the line of the alias that crosses it
    with pytest.raises(InputError, match="expands to more than 200000 values") as info:
        load_yaml_text("\n".join(lines) + "\n", "bomb.yaml")
    assert info.value.line == 6
    small = load_yaml_text("\n".join(lines[:4]) + "\n", "ok.yaml")   # 9^4 values: loads
    assert small.value["d"][0] is small.value["c"]  # shared, not copied
    assert small.line("d") == 4


def test_alias_bomb_through_the_cli_is_a_one_line_error(tmp_path):
    levels = "abcdefghi"
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x"]']
    for prev, cur in zip(levels, levels[1:]):
        lines.append(f"{cur}: &{cur} [" + ",".join([f"*{prev}"] * 9) + "]")
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    proc = _verify(str(path), timeout=60)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


@pytest.mark.parametrize("text,unit,words", [
    ("1e400 s", "s", "must be finite"),
    ("nan m", "m", "must be finite"),
    ("1 kg=2", "kg", "not a quantity"),
])
def test_quantities_must_be_finite_and_well_formed(text, unit, words):
    with pytest.raises(UnitParseError, match=words):
        parse_quantity(text, unit)


def test_infinite_period_is_one_line():
    proc = _verify("design", "--period", "1e400 s")
    assert proc.returncode == 2
    assert proc.stderr.strip() == "error: --period: must be finite, got '1e400 s'"


def test_push_outside_the_run():
    with pytest.raises(InputError, match=r"push at 50 s is outside the run \[0 s, 2 s\)") as e:
        scenario_from_text("scenario:\n  duration: 2 s\n"
                           "  push: {time: 50 s, force: 1 N, duration: 0.1 s}\n")
    assert e.value.line == 3 and e.value.field == "scenario.push.time"


def test_ground_angle_beyond_half_a_turn(tmp_path):
    from importlib import resources

    from verifier.vehicle import load_vehicle
    text = resources.files("verifier").joinpath("data", "vehicle.yaml").read_text()
    path = tmp_path / "v.yaml"
    path.write_text(text.replace("ground_angle: 90 deg", "ground_angle: 400 deg"))
    with pytest.raises(InputError, match="never reaches the ground"):
        load_vehicle(path)


def test_no_arguments_prints_usage_on_stderr():
    proc = _verify()
    assert proc.returncode == 2 and proc.stdout == "" and "usage: verify" in proc.stderr
