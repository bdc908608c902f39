"""The run's unit table (verifier/unit_table.py) against pint, the independent reference: every
entry's SI factor and dimension, every conversion the table answers bit for bit, the texts it
leaves to pint."""

from __future__ import annotations

import random
import re

import pint
import pytest

from verifier import unit_table, units
from verifier.units import UnitParseError, base_unit_dimensions, parse_quantity

UREG = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)   # pint itself, not the tool
SI_TARGETS = [u for u, (f, _) in unit_table.UNITS.items() if f == 1.0]
RNG = random.Random(8)
BIG = "9007199254740993"   # 2**53 + 1
VALUES = ([BIG] + ["0", "-0", "1", "30", "-7", "+2", "0.5", ".25", "-0.0", "1e-3", "2.5E2", "0.1",
           "3.3333333", "123456.789", "9007199254740992"]
          + [repr(RNG.uniform(-1e3, 1e3)) for _ in range(40)]
          + [repr(RNG.lognormvariate(0, 8)) for _ in range(20)])


def _pint_si(text: str, target: str) -> float:
    return float(UREG.Quantity(text).to(target or "dimensionless").magnitude)


@pytest.mark.parametrize("unit", unit_table.UNITS)
def test_every_entry_has_pints_factor_and_dimension(unit):
    factor, dims = unit_table.UNITS[unit]
    q = UREG.Quantity(1, unit or "dimensionless").to_base_units()
    assert float(q.magnitude) == factor       # bit for bit, not approximately
    assert unit_table.dimensions(dims) == dict(UREG.Quantity(1, unit or "").dimensionality)


@pytest.mark.parametrize("unit", unit_table.UNITS)
def test_every_conversion_the_table_answers_is_pints(unit):
    _, dims = unit_table.UNITS[unit]
    for target in SI_TARGETS:
        for v in VALUES:
            text = f"{v} {unit}" if unit else v
            mine = unit_table.si_value(text, target)
            if unit_table.UNITS[target][1] != dims:
                assert mine is None, (text, target)
                continue
            ref = _pint_si(text, target)
            # the table answers every plain decimal, except an integer beyond 2**53 that
            # pint multiplies exactly: that one is left to pint
            assert (mine is None) == (v == BIG), (text, target)
            if mine is not None:
                assert repr(mine) == repr(ref), (text, target)   # repr: -0.0 is not 0.0
            assert repr(parse_quantity(text, target)) == repr(ref)


@pytest.mark.parametrize("text, target", [
    ("0.02 N*m*s/rad", "N*m*s/rad"), ("1 kgf", "N"), ("25 degC", "K"), ("3 m / 2", "m"),
    ("10cm", "m"), ("2 mm", "cm"), ("1 ms + 1 s", "s"), ("1 inch", "m"), ("90 deg", "rad"),
])
def test_texts_outside_the_table_go_to_pint(text, target):
    assert parse_quantity(text, target) == pytest.approx(_pint_si(text, target), rel=1e-15)


@pytest.mark.parametrize("text, unit, message", [
    ("5 s", "m", "wrong dimension: '5 s' is [time], expected m ([length])"),
    (5, "m", "missing unit: write e.g. '5 m'"),
    ("5", "m", "wrong dimension: '5' is dimensionless, expected m ([length])"),
    ("5 parsec/fortnightx", "m", "unknown unit"),
    ("1 kg=2", "kg", "not a quantity"),
    ("inf s", "s", "must be finite"),
])
def test_errors_are_pints_path_unchanged(text, unit, message):
    with pytest.raises(UnitParseError, match=re.escape(message)):
        parse_quantity(text, unit)


def test_base_unit_dimensions_are_pints():
    names = ("kilogram", "meter", "second", "ampere", "kelvin", "mole", "candela")
    rng = random.Random(2)
    cases = [tuple(int(i == k) for i in range(7)) for k in range(7)]
    cases += [tuple(rng.randint(-3, 3) for _ in range(7)) for _ in range(50)] + [(0,) * 7]
    for exps in cases:
        unit = UREG.dimensionless
        for name, e in zip(names, exps):
            unit = unit * UREG.Unit(name) ** e
        assert base_unit_dimensions(exps) == dict(unit.dimensionality), exps


def test_the_registry_is_still_there_for_everything_else():
    assert units.ureg.Quantity("1 LSB").dimensionless
    assert float(units.ureg.Quantity("1 g0").to("m/s^2").magnitude) == 9.80665
