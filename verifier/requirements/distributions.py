"""Distributions of a campaign's varied values and the samplers that draw them.

A sampler (:func:`unit_samples`: ``random``, ``latin-hypercube`` or ``sobol``, from
``scipy.stats.qmc``) draws points of the unit hypercube, one column per varied value; each
column goes through the inverse CDF of its distribution (``scipy.stats``), so the same
sampler serves every distribution and a quasi-random design keeps its space filling.

Distributions, written in a campaign's ``vary`` block (every quantity with a unit, or
relative to the nominal value with ``%``)::

    normal:           {mean: Q, std: Q}            mean defaults to the nominal value
    truncated-normal: {mean: Q, std: Q, low: Q, high: Q}
    uniform:          {low: Q, high: Q}
    log-normal:       {median: Q, sigma: 0.1}      sigma: standard deviation of ln(x)
    choice:           [Q, Q, ...]   or {values: [...], weights: [...]}
    integers:         {low: N, high: N}            both ends included (seeds, counts)

A relative location (mean, median, low, high) ``p %`` is nominal x (1 + p/100); a relative
spread (std) ``p %`` is |nominal| x p/100.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats
from scipy.stats import qmc

from ..errors import InputError
from ..units import ureg

SAMPLERS = ("random", "latin-hypercube", "sobol")
#: distribution name -> (required keys, optional keys)
DISTRIBUTIONS = {
    "normal": (("std",), ("mean",)),
    "truncated-normal": (("std", "low", "high"), ("mean",)),
    "uniform": (("low", "high"), ()),
    "log-normal": (("sigma",), ("median",)),
    "choice": ((), ()),
    "integers": (("low", "high"), ()),
}
#: keys that are a location (relative: nominal x (1 + p)) rather than a spread
_LOCATION = ("mean", "low", "high", "median")
_PERCENT = re.compile(r"^\s*([-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?)\s*%\s*$")
#: keep u off 0 and 1, where the inverse CDF of an unbounded distribution is infinite
_EDGE = 1e-12


def unit_samples(sampler: str, n: int, d: int, seed: int) -> np.ndarray:
    """``n`` points of [0, 1)^d from ``sampler``, reproducible from ``seed``.

    ``random`` and ``sobol`` are prefixes of one sequence (the first n of 2n samples are the
    n samples), so ``--samples`` gives a subset of the full campaign; a Latin hypercube is
    stratified for its own n. Sobol is scrambled (Owen), so its points are random but keep
    their low discrepancy; balance is best for n a power of two."""
    if d == 0:
        return np.zeros((n, 0))
    if sampler == "random":
        return np.random.default_rng(seed).random((n, d))
    if sampler == "latin-hypercube":
        return qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(n)
    if sampler == "sobol":
        with warnings.catch_warnings():   # balance for n not a power of 2: see above
            warnings.simplefilter("ignore", UserWarning)
            return qmc.Sobol(d=d, scramble=True, rng=np.random.default_rng(seed)).random(n)
    raise ValueError(f"unknown sampler {sampler!r}")


@dataclass
class Distribution:
    """One varied value: ``path`` (as in a sweep, or ``vehicle.<section>.<key>``,
    ``design.<key>``), its distribution, and the unit its samples are written in."""

    path: str
    kind: str
    unit: str | None            #: pint unit the samples are in; None: an integer
    nominal: float | None       #: in ``unit``; None where unknown
    frozen: Any = None          #: scipy.stats frozen distribution (continuous kinds)
    values: list = field(default_factory=list)     #: choice: values (in ``unit``)
    weights: list = field(default_factory=list)    #: choice: probabilities
    low: int = 0                #: integers
    high: int = 0
    params: dict = field(default_factory=dict)     #: parameters in ``unit`` (reports)

    def sample(self, u: np.ndarray) -> np.ndarray:
        """Values for the unit-interval points ``u`` (inverse CDF)."""
        u = np.clip(np.asarray(u, float), _EDGE, 1 - _EDGE)
        if self.kind == "integers":
            k = np.floor(self.low + u * (self.high - self.low + 1))
            return np.minimum(k, self.high).astype(np.int64)
        if self.kind == "choice":
            edges = np.cumsum(self.weights)
            edges[-1] = 1.0
            idx = np.searchsorted(edges, u, side="right")
            return np.asarray(self.values, dtype=object if self.unit is None else float)[
                np.minimum(idx, len(self.values) - 1)]
        return self.frozen.ppf(u)

    def text(self, value) -> Any:
        """The sampled value as the scenario, vehicle or design block takes it."""
        if self.unit is None:
            return int(value)
        if not self.unit:
            return repr(float(value))
        return f"{float(value)!r} {self.unit}"

    def describe(self) -> str:
        """One line for the reports, e.g. ``normal(mean 0.5 kg, std 0.025 kg)``."""
        u = f" {self.unit}" if self.unit else ""
        if self.kind == "choice":
            return "choice(" + ", ".join(f"{v:g}{u}" if isinstance(v, float) else str(v)
                                         for v in self.values) + ")"
        if self.kind == "integers":
            return f"integers({self.low}..{self.high})"
        parts = ", ".join(f"{k} {v:.6g}{'' if k == 'sigma' else u}"
                          for k, v in self.params.items())
        return f"{self.kind}({parts})"


def _relative(raw) -> float | None:
    if isinstance(raw, str):
        m = _PERCENT.match(raw)
        if m:
            return float(m.group(1)) / 100.0
    return None


def _value(node, path: str, raw, unit: str | None, nominal: float | None, key: str) -> float:
    """A distribution parameter in ``unit``: absolute with a unit, or relative (%)."""
    rel = _relative(raw)
    if rel is not None:
        if nominal is None:
            raise node.error(path, f"'{raw}' is relative to the nominal value, which is not "
                             "known for this path: give the value with its unit")
        if key in _LOCATION:
            return nominal * (1.0 + rel)
        if nominal == 0:
            raise node.error(path, f"'{raw}' of a nominal value of 0 is 0: give the spread "
                             "with its unit (e.g. '0.5 deg/s')")
        return abs(nominal) * rel
    if unit is None:   # an integer path (seed)
        if isinstance(raw, bool) or not isinstance(raw, int):
            raise node.error(path, f"expected an integer, got {raw!r}")
        return float(raw)
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise node.error(path, f"expected a quantity with a unit (e.g. '5 kg') or a "
                         f"percentage of the nominal value (e.g. '5 %'), got {raw!r}")
    if isinstance(raw, (int, float)):
        if unit:
            raise node.error(path, f"missing unit: write '{raw} {unit}' or a percentage "
                             "of the nominal value (e.g. '5 %')")
        value = float(raw)
    else:
        try:
            q = ureg.Quantity(raw.strip())
        except Exception:
            raise node.error(path, f"not a quantity: '{raw}' (write e.g. '5 kg' or "
                             "'5 %')") from None
        try:
            value = float(q.to(unit or "dimensionless").magnitude) if hasattr(q, "to") \
                else float(q)
        except Exception:
            want = unit or "a dimensionless number"
            raise node.error(path, f"'{raw}' cannot be converted to {want} (the unit of "
                             "this path)") from None
    if not math.isfinite(value):
        raise node.error(path, f"must be finite, got {raw!r}")
    return value


def parse_distribution(node, path: str, spec, unit: str | None,
                       nominal: float | None, name: str | None = None) -> Distribution:
    """The distribution written at ``path`` (a one-key mapping) of the value ``name`` (its
    varied path, default ``path``) in ``unit`` whose nominal value (in ``unit``) is
    ``nominal``. Raises InputError at the line."""
    d = _parse(node, path, spec, unit, nominal)
    d.path = name or path
    return d


def _parse(node, path, spec, unit, nominal) -> Distribution:
    names = ", ".join(DISTRIBUTIONS)
    if not isinstance(spec, dict) or len(spec) != 1:
        got = f"keys {', '.join(map(str, spec))}" if isinstance(spec, dict) and spec else \
            repr(spec)
        raise node.error(path, f"expected one distribution, e.g. {{normal: {{std: 5 %}}}} "
                         f"(one of {names}), got {got}")
    kind, body = next(iter(spec.items()))
    if kind not in DISTRIBUTIONS:
        from ..names import did_you_mean
        raise node.error(f"{path}.{kind}", f"unknown distribution '{kind}' (one of {names})"
                         f"{did_you_mean(str(kind), list(DISTRIBUTIONS))}")
    dpath = f"{path}.{kind}"
    if kind == "choice":
        return _choice(node, dpath, body, unit, nominal)
    required, optional = DISTRIBUTIONS[kind]
    if not isinstance(body, dict):
        raise node.error(dpath, f"expected a mapping of {', '.join(required + optional)}, "
                         f"got {body!r}")
    for key in body:
        if key not in required + optional:
            from ..names import did_you_mean
            raise node.error(f"{dpath}.{key}", f"unknown key '{key}' of {kind} (keys: "
                             f"{', '.join(required + optional)})"
                             f"{did_you_mean(str(key), list(required + optional))}")
    for key in required:
        if key not in body:
            raise node.error(dpath, f"{kind} needs '{key}'")
    if kind == "integers":
        return _integers(node, path, dpath, body, unit, nominal)
    if unit is None:
        raise node.error(dpath, f"'{path}' takes integers: use integers or choice")
    return _continuous(node, path, dpath, kind, body, unit, nominal)


def _integers(node, path, dpath, body, unit, nominal) -> Distribution:
    """``integers: {low, high}`` (a seed, or another integer path)."""
    lo, hi = body["low"], body["high"]
    for key, v in (("low", lo), ("high", hi)):
        if isinstance(v, bool) or not isinstance(v, int):
            raise node.error(f"{dpath}.{key}", f"expected an integer, got {v!r}")
    if unit not in (None, ""):
        raise node.error(dpath, f"integers are for integer paths (seed); this value is in "
                         f"{unit}: use uniform")
    if hi < lo:
        raise node.error(f"{dpath}.high", f"high {hi} is below low {lo}")
    if unit is None and lo < 0:
        raise node.error(f"{dpath}.low", "seeds are non-negative integers")
    return Distribution(path, "integers", None, nominal, low=int(lo), high=int(hi),
                        params={"low": lo, "high": hi})


def _continuous(node, path, dpath, kind, body, unit, nominal) -> Distribution:
    """A distribution of a value with a unit (every kind but integers and choice)."""
    def val(key, default=None):
        if key not in body:
            if default is None:
                raise node.error(dpath, f"{kind} needs '{key}' (the nominal value is not known "
                                 "for this path)")
            return default
        return _value(node, f"{dpath}.{key}", body[key], unit, nominal, key)

    if kind == "log-normal":
        sigma = body["sigma"]
        rel = _relative(sigma)
        if rel is None and (isinstance(sigma, bool) or not isinstance(sigma, (int, float))):
            raise node.error(f"{dpath}.sigma", f"sigma is the standard deviation of ln(x), a "
                             f"number (e.g. 0.1) or a percentage (10 %), got {sigma!r}")
        sigma = float(rel if rel is not None else sigma)
        median = val("median", nominal)
        if sigma <= 0:
            raise node.error(f"{dpath}.sigma", f"sigma must be positive, got {body['sigma']!r}")
        if median <= 0:
            raise node.error(f"{dpath}.median", "a log-normal value is positive: the median "
                             f"must be above 0, got {median:g}")
        return Distribution(path, kind, unit, nominal, stats.lognorm(s=sigma, scale=median),
                            params={"median": median, "sigma": sigma})
    if kind == "uniform":
        lo, hi = val("low"), val("high")
        if hi <= lo:
            raise node.error(f"{dpath}.high", f"high ({hi:g} {unit}) must be above low "
                             f"({lo:g} {unit})")
        return Distribution(path, kind, unit, nominal, stats.uniform(loc=lo, scale=hi - lo),
                            params={"low": lo, "high": hi})
    mean, std = val("mean", nominal), val("std")
    if std <= 0:
        raise node.error(f"{dpath}.std", f"std must be positive, got {body['std']!r}")
    if kind == "normal":
        return Distribution(path, kind, unit, nominal, stats.norm(loc=mean, scale=std),
                            params={"mean": mean, "std": std})
    lo, hi = val("low"), val("high")
    if hi <= lo:
        raise node.error(f"{dpath}.high", f"high ({hi:g} {unit}) must be above low "
                         f"({lo:g} {unit})")
    a, b = (lo - mean) / std, (hi - mean) / std
    return Distribution(path, kind, unit, nominal,
                        stats.truncnorm(a, b, loc=mean, scale=std),
                        params={"mean": mean, "std": std, "low": lo, "high": hi})


def _choice(node, dpath, body, unit, nominal) -> Distribution:
    weights = None
    if isinstance(body, dict):
        extra = [k for k in body if k not in ("values", "weights")]
        if extra:
            raise node.error(f"{dpath}.{extra[0]}", f"unknown key '{extra[0]}' of choice "
                             "(values, weights)")
        if "values" not in body:
            raise node.error(dpath, "choice needs 'values'")
        values, weights = body["values"], body.get("weights")
        vpath = f"{dpath}.values"
    else:
        values, vpath = body, dpath
    if not isinstance(values, list) or not values:
        raise node.error(vpath, f"expected a non-empty list of values, got {values!r}")
    vals = [_value(node, f"{vpath}.{i}", v, unit, nominal, "mean") for i, v in enumerate(values)]
    if unit is None:
        vals = [int(v) for v in vals]
    if weights is None:
        w = [1.0 / len(vals)] * len(vals)
    else:
        if not isinstance(weights, list) or len(weights) != len(vals) or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and x >= 0
                for x in weights) or sum(weights) <= 0:
            raise node.error(f"{dpath}.weights", f"expected {len(vals)} non-negative numbers "
                             "with a positive sum, one per value")
        total = float(sum(weights))
        w = [x / total for x in weights]
    return Distribution(dpath, "choice", unit, nominal, values=vals,
                        weights=w, params={})
