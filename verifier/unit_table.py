"""The units a run reads, with their SI factor and dimension, resolved without pint.

A run (``verify simulate``, a campaign sample) parses a handful of quantity texts - the
scenario's ``30 s``, ``1 ms``, ``0.5 m``, a ``--step`` - and checks the dimension of the
FMUs' parameters, whose units come with SI exponents from their modelDescription. Building
pint's registry for that was more than a third of the command's start-up. This table answers
those cases; anything else (a compound unit not listed here, an offset unit such as degC,
arithmetic in the text) is left to pint, which stays the one reference: the tests check every
entry against pint, factor and conversion bit for bit.

A quantity ``value * unit`` is ``value * factor`` in SI; a unit's dimension is the tuple of its
exponents of kg, m, s, A, K, mol, cd (FMI 2.0's ``BaseUnit`` order; the radian is dimensionless
in SI, as in pint).
"""

from __future__ import annotations

import math
import re

#: pint's names of the dimensions of kg, m, s, A, K, mol, cd (FMI 2.0 ``BaseUnit`` order)
DIMENSION_NAMES = ("[mass]", "[length]", "[time]", "[current]", "[temperature]",
                   "[substance]", "[luminosity]")

_NONE = (0, 0, 0, 0, 0, 0, 0)
_MASS = (1, 0, 0, 0, 0, 0, 0)
_LENGTH = (0, 1, 0, 0, 0, 0, 0)
_TIME = (0, 0, 1, 0, 0, 0, 0)
_SPEED = (0, 1, -1, 0, 0, 0, 0)
_RATE = (0, 0, -1, 0, 0, 0, 0)
_FORCE = (1, 1, -2, 0, 0, 0, 0)
_TORQUE = (1, 2, -2, 0, 0, 0, 0)

#: unit text -> (SI factor, dimension). The factors are written as pint derives them from its
#: definitions (``rpm`` is revolution / minute = 2 pi * 60**-1, not 2 pi / 60: one bit apart),
#: so a value converts to the same float either way; the tests compare every entry with pint.
UNITS: dict[str, tuple[float, tuple[int, ...]]] = {
    "": (1.0, _NONE),
    "dimensionless": (1.0, _NONE),
    "s": (1.0, _TIME),
    "ms": (1e-3, _TIME),
    "us": (1e-6, _TIME),
    "min": (60.0, _TIME),
    "h": (3600.0, _TIME),
    "m": (1.0, _LENGTH),
    "cm": (1e-2, _LENGTH),
    "mm": (1e-3, _LENGTH),
    "km": (1e3, _LENGTH),
    "rad": (1.0, _NONE),
    "mrad": (1e-3, _NONE),
    "deg": (math.pi / 180, _NONE),
    "m/s": (1.0, _SPEED),
    "cm/s": (1e-2, _SPEED),
    "mm/s": (1e-3, _SPEED),
    "rad/s": (1.0, _RATE),
    "deg/s": (math.pi / 180, _RATE),
    "rpm": (2 * math.pi * 60 ** -1, _RATE),
    "Hz": (1.0, _RATE),
    "kg": (1.0, _MASS),
    "g": (1e-3, _MASS),
    "N": (1.0, _FORCE),
    "N*m": (1.0, _TORQUE),
}

# a decimal number (no inf/nan, no Unicode digits), then the unit text
_QUANTITY = re.compile(r"\s*([+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)\s*(.*?)\s*")


def si_value(text: str, target: str) -> float | None:
    """SI value of the quantity ``text`` (``"10 cm"``) in the SI unit ``target`` (``"m"``),
    or None when the table cannot answer: a unit not in it, a target that is not SI (factor
    1), another dimension (the caller's pint path then says what is wrong), anything but a
    plain decimal number followed by a unit."""
    want = UNITS.get(target)
    if want is None or want[0] != 1.0:
        return None
    m = _QUANTITY.fullmatch(text)
    if m is None:
        return None
    have = UNITS.get(m.group(2))
    if have is None or have[1] != want[1]:
        return None
    number = m.group(1)
    if any(c in number for c in ".eE"):
        return float(number) * have[0]
    # pint reads an integer literal as an int ("-0 m" is 0.0, not -0.0) and multiplies it
    # exactly by an integer factor (min, h): the same single rounding as float * float
    # only while the integer is exact as a float
    value = int(number)
    return float(value) * have[0] if abs(value) <= 2 ** 53 else None


def dimensions(exponents) -> dict[str, int]:
    """Pint's dimensionality (``{"[length]": 1, "[time]": -1}``) of the SI exponents of kg,
    m, s, A, K, mol, cd, in that order; zero exponents are left out."""
    out = {}
    for name, e in zip(DIMENSION_NAMES, exponents):
        if e:
            out[name] = int(e) if float(e).is_integer() else float(e)
    return out
