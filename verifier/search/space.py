"""The box a search explores: bounded inputs with units, mapped to the unit cube.

Optimizers work in [0, 1]^d so that no input dominates by its unit (a force in N beside a
duration in s); :meth:`Box.point` maps a point of the cube back to the quantity texts that a
sweep point uses (``{"push.force": "3.2 N"}``), so every trial value goes through the same
unit and range checks as a value written in the file. A dimension may be logarithmic (design
inputs such as Bryson limits span decades: a factor is the natural step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np


@dataclass(frozen=True)
class Dimension:
    """One bounded input: ``path`` (dotted), ``low``/``high`` in ``unit`` (as written)."""

    path: str
    low: float
    high: float
    unit: str              #: the unit trial values are written in ('' for a pure number)
    log: bool = False      #: uniform in log(value) rather than in value

    def value(self, u: float) -> float:
        """The value at ``u`` in [0, 1] (clipped), in ``unit``."""
        u = min(1.0, max(0.0, float(u)))
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)

    def unit_coordinate(self, value: float) -> float:
        """Inverse of :meth:`value`."""
        if self.log:
            return (math.log(value) - math.log(self.low)) / (math.log(self.high)
                                                             - math.log(self.low))
        return (value - self.low) / (self.high - self.low)

    def text(self, value: float) -> str:
        """``value`` as quantity text with :attr:`unit`, e.g. '0.1 s'."""
        return f"{value:.12g} {self.unit}".strip()


@dataclass(frozen=True)
class Box:
    dimensions: tuple[Dimension, ...]

    @property
    def size(self) -> int:
        return len(self.dimensions)

    def point(self, u: Sequence[float]) -> dict[str, str]:
        """``{path: quantity text}`` of the cube point ``u``."""
        return {d.path: d.text(d.value(x)) for d, x in zip(self.dimensions, u)}

    def values(self, u: Sequence[float]) -> dict[str, float]:
        """``{path: value in its unit}`` of the cube point ``u`` (for reports)."""
        return {d.path: d.value(x) for d, x in zip(self.dimensions, u)}

    def describe(self) -> list[dict[str, Any]]:
        """Each dimension as a dict: parameter, low and high in its unit, unit, scale."""
        return [{"parameter": d.path, "low": d.low, "high": d.high, "unit": d.unit,
                 "scale": "log" if d.log else "linear"} for d in self.dimensions]


def uniform_points(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    """``n`` points uniform in the unit cube (the random-sampling baseline)."""
    return rng.random((n, d))
