"""Units used by the FMUs, as FMI 2.0 ``<UnitDefinitions>`` entries.

Each unit maps to its SI base-unit exponents (kg, m, s, A, K, mol, cd, rad) and a factor:
value_in_base_units = factor * value + offset. FMI 2.0 exponents are integers, so a noise
density per sqrt(Hz) cannot be expressed with BaseUnit; those units carry no BaseUnit element
(allowed by the schema) and the variable description states the unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class FmiUnit:
    name: str
    exponents: dict[str, int] | None  #: None: no BaseUnit element
    factor: float = 1.0
    offset: float = 0.0


def _u(name: str, factor: float = 1.0, **exponents: int) -> FmiUnit:
    assert set(exponents) <= set(BASE), exponents
    return FmiUnit(name, exponents, factor)


UNITS: dict[str, FmiUnit] = {u.name: u for u in (
    _u("1"),
    _u("m", m=1),
    _u("s", s=1),
    _u("1/s", s=-1),
    _u("Hz", s=-1),
    _u("kg", kg=1),
    _u("rad", rad=1),
    _u("m/s", m=1, s=-1),
    _u("m/s2", m=1, s=-2),
    _u("rad/s", rad=1, s=-1),
    _u("rad/s2", rad=1, s=-2),
    _u("rpm", 2 * math.pi / 60, rad=1, s=-1),
    _u("N", kg=1, m=1, s=-2),
    _u("N.m", kg=1, m=2, s=-2),
    _u("N.m/s", kg=1, m=2, s=-3),
    _u("kg.m2", kg=1, m=2),
    _u("N.m.s/rad", kg=1, m=2, s=-1, rad=-1),
    _u("N.m/rad", kg=1, m=2, s=-2, rad=-1),
    _u("N/m", kg=1, s=-2),            # PlantHiFi ground contact stiffness
    _u("N.s/m", kg=1, s=-1),          # PlantHiFi ground contact damping
    _u("A", A=1),
    _u("V", kg=1, m=2, s=-3, A=-1),
    _u("Ohm", kg=1, m=2, s=-3, A=-2),
    _u("H", kg=1, m=2, s=-2, A=-2),
    _u("V.s/rad", kg=1, m=2, s=-2, A=-1, rad=-1),
    _u("s/rad", s=1, rad=-1),        # gyro sensitivity: LSB (dimensionless) per rad/s
    _u("s2/m", s=2, m=-1),           # accelerometer sensitivity: LSB per m/s^2
    FmiUnit("rad/s/sqrt(Hz)", None),
    FmiUnit("m/s2/sqrt(Hz)", None),
)}


def _name_from_exponents(exps: dict[str, int]) -> str:
    num = [f"{k}{e if e != 1 else ''}" for k, e in exps.items() if e > 0]
    den = [f"{k}{-e if e != -1 else ''}" for k, e in exps.items() if e < 0]
    text = ".".join(num) or "1"
    if den:
        text += "/" + (den[0] if len(den) == 1 else "(" + ".".join(den) + ")")
    return text


def ratio_unit(num: str, den: str) -> str:
    """Name of a unit equal to ``num``/``den`` (both in :data:`UNITS`), registering it if new.

    Used for the gains and matrices of the controller, whose units follow from the units of
    the states, the measurements and the torque. Reuses an existing factor-1 unit with the
    same exponents when there is one, so the result is deterministic.
    """
    a, b = UNITS[num], UNITS[den]
    exps = {k: a.exponents.get(k, 0) - b.exponents.get(k, 0) for k in BASE}
    exps = {k: e for k, e in exps.items() if e}
    for unit in UNITS.values():
        if unit.exponents is not None and unit.factor == 1.0 and unit.offset == 0.0 \
                and {k: e for k, e in unit.exponents.items() if e} == exps:
            return unit.name
    name = _name_from_exponents(exps)
    UNITS[name] = FmiUnit(name, exps)
    return name
