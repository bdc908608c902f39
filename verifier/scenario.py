"""The ``scenario:`` block: what a run feeds the closed loop and for how long.

Shared by ``verify simulate SCENARIO.yaml`` and the requirements files. Every quantity
carries a unit and is stored in SI; every error names ``file:line`` and the dotted key.

Format::

    scenario:
      duration: 30 s
      start: 0 s               # optional, default 0 s (t0 of the run)
      step: 1 ms               # communication step (default 1 ms)
      scheme: gauss-seidel     # or jacobi (default gauss-seidel)
      seed: 1                  # sensor noise seed (default 1)
      initial_state: {x_t: 0 m, theta: 0 deg, x_t_dot: 0 m/s, theta_dot: 0 deg/s}
      setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
      push: {time: 5 s, force: 4 N, duration: 0.1 s}
      parameters:
        plant.b_w: 0.02 N*m*s/rad

Setpoint kinds (x_ref(t) in m; before/after a table it holds the end values):

* ``constant``: ``value``
* ``step``: ``time``, ``initial`` (default 0 m), ``final``
* ``sine``: ``offset + amplitude * sin(2 pi t / period + phase)`` (offset, phase default 0)
* ``ramp``: ``initial + slope * max(0, t - start)`` (start default 0 s, initial default 0 m)
* ``table``: ``points: [[0 s, 0 m], [5 s, 1 m], ...]`` piecewise linear, times increasing

A bare quantity (``setpoint: 0.2 m``) is a constant setpoint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import units
from .errors import InputError
from .master.schemes import DEFAULT_SCHEME, SCHEMES as _SCHEMES, scheme_named
from .names import did_you_mean
from .timegrid import FILE_WORDING, check_positive, check_steps
from .units import UnitParseError, parse_quantity
from .yamlfile import Node, load_yaml_text, read_text_file

SCHEMES = tuple(_SCHEMES)
DEFAULT_STEP = 1e-3
MAX_START = 1e9   #: s; the largest scenario.start (about 31.7 years)
MAX_STOP = 1e10   #: s; the latest stop time (the log's uint64 nanoseconds end at 1.8e10 s)

#: initial_state key -> SI unit
STATE_UNITS = {"x_t": "m", "theta": "rad", "x_t_dot": "m/s", "theta_dot": "rad/s"}

#: setpoint kind -> {parameter: (unit, default or None if required)}
SETPOINT_KINDS: dict[str, dict[str, tuple[str, float | None]]] = {
    "constant": {"value": ("m", None)},
    "step": {"time": ("s", None), "initial": ("m", 0.0), "final": ("m", None)},
    "sine": {"amplitude": ("m", None), "period": ("s", None), "offset": ("m", 0.0),
             "phase": ("rad", 0.0)},
    "ramp": {"start": ("s", 0.0), "slope": ("m/s", None), "initial": ("m", 0.0)},
    "table": {},  # points handled separately
}

_TOP_KEYS = ("duration", "start", "step", "scheme", "seed", "initial_state", "setpoint",
             "push", "parameters")


@dataclass(frozen=True)
class Setpoint:
    """Position setpoint x_ref(t) [m]. ``params`` are SI; a table keeps ``times``/``values``."""

    kind: str = "constant"
    params: dict[str, float] = field(default_factory=lambda: {"value": 0.0})
    times: tuple[float, ...] = ()
    values: tuple[float, ...] = ()

    def value(self, t):
        """x_ref at time(s) ``t`` [s] -> [m]; accepts a scalar or a numpy array."""
        import numpy as np   # here: parsing a scenario for a run does without it

        t = np.asarray(t, dtype=float)
        p = self.params
        if self.kind == "constant":
            out = np.full_like(t, p["value"])
        elif self.kind == "step":
            out = np.where(t >= p["time"], p["final"], p["initial"])
        elif self.kind == "sine":
            out = p["offset"] + p["amplitude"] * np.sin(2 * math.pi * t / p["period"] + p["phase"])
        elif self.kind == "ramp":
            out = p["initial"] + p["slope"] * np.maximum(0.0, t - p["start"])
        elif self.kind == "table":
            out = np.interp(t, self.times, self.values)
        else:  # pragma: no cover - parse_scenario only builds known kinds
            raise ValueError(self.kind)
        return float(out) if out.ndim == 0 else out


#: relative tolerance of the push pulse's ends (fmus/scenario/model.c, PULSE_TOL)
PULSE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Push:
    """Rectangular horizontal force pulse at the chassis centre of mass: ``force`` [N] on
    ``time <= t < time + duration`` [s] on the communication grid, both ends compared with a
    tolerance of :data:`PULSE_TOLERANCE` (1 s + |t|), so that a time that misses a grid point
    by rounding counts as that point - the Scenario FMU's definition, exactly (a 0.1 s push
    with 1 ms steps is on for 100 steps at any start time)."""

    time: float
    force: float
    duration: float

    def value(self, t):
        """The force in N at time(s) ``t`` in s: a float for a scalar ``t``, else an array."""
        import numpy as np   # here: parsing a scenario for a run does without it

        t = np.asarray(t, dtype=float)
        tol = PULSE_TOLERANCE * (1.0 + np.abs(t))
        on = (t >= self.time - tol) & (t < self.time + self.duration - tol)
        out = np.where(on, self.force, 0.0)
        return float(out) if out.ndim == 0 else out


@dataclass(frozen=True)
class Scenario:
    """A parsed scenario, SI throughout.

    ``parameters`` maps ``component.variable`` to an SI value (float, or int/bool when the
    file gave a bare integer/boolean); ``parameter_dims`` keeps the pint dimensionality of
    each given quantity (``None`` for bare numbers) so the master can check it against the
    FMU's declared unit; ``parameter_lines`` keeps the source line for error messages.
    """

    duration: float = 10.0
    step: float = DEFAULT_STEP
    scheme: str = DEFAULT_SCHEME
    seed: int = 1
    initial_state: dict[str, float] = field(default_factory=dict)
    setpoint: Setpoint = field(default_factory=Setpoint)
    push: Push | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    start: float = 0.0
    file: str | None = None
    text: str | None = None   #: source text of the file (logged as metadata)
    parameter_dims: dict[str, dict | None] = field(default_factory=dict)
    parameter_lines: dict[str, int | None] = field(default_factory=dict)

    @property
    def stop(self) -> float:
        return self.start + self.duration

    @property
    def n_steps(self) -> int:
        """Number of communication steps; the grid is start + k*step, k = 0..n_steps."""
        return int(round(self.duration / self.step))

    def parameter_error(self, name: str, message: str) -> InputError:
        """An :class:`InputError` pointing at the line of parameter override ``name``."""
        return InputError(message, file=self.file, line=self.parameter_lines.get(name),
                          field=f"scenario.parameters.{name}")


# --------------------------------------------------------------------------------------
# parsing


def _q(node: Node, path: str, value, unit: str) -> float:
    try:
        q = parse_quantity(value, unit)
    except UnitParseError as exc:
        raise node.error(path, str(exc)) from None
    if not math.isfinite(q):
        raise node.error(path, f"must be a finite quantity, got {value!r}")
    return q


def _mapping(node: Node, path: str, value, allowed) -> dict:
    if not isinstance(value, dict):
        raise node.error(path, f"expected a mapping with keys {', '.join(allowed)}")
    for key in value:
        if key not in allowed:
            raise node.error(f"{path}.{key}", f"unknown key '{key}'{did_you_mean(key, allowed)}")
    return value


def _setpoint(node: Node, path: str, value) -> Setpoint:
    if not isinstance(value, dict):
        return Setpoint("constant", {"value": _q(node, path, value, "m")})
    kind = value.get("kind")
    if kind is None:
        raise node.error(path, f"missing 'kind' (one of {', '.join(SETPOINT_KINDS)})")
    if kind not in SETPOINT_KINDS:
        raise node.error(f"{path}.kind", f"unknown setpoint kind '{kind}' (one of "
                         f"{', '.join(SETPOINT_KINDS)}){did_you_mean(str(kind), SETPOINT_KINDS)}")
    spec = SETPOINT_KINDS[kind]
    allowed = ["kind", *spec] + (["points"] if kind == "table" else [])
    _mapping(node, path, value, allowed)
    params: dict[str, float] = {}
    for key, (unit, default) in spec.items():
        if key in value:
            params[key] = _q(node, f"{path}.{key}", value[key], unit)
        elif default is None:
            raise node.error(path, f"setpoint kind '{kind}' needs '{key}'")
        else:
            params[key] = default
    if kind == "sine" and params["period"] <= 0:
        raise node.error(f"{path}.period", "period must be positive")
    if kind != "table":
        return Setpoint(kind, params)
    points = value.get("points")
    if not isinstance(points, list) or not points:
        raise node.error(path, "table setpoint needs 'points: [[t, x_ref], ...]' (at least one)")
    if len(points) > TABLE_SIZE:
        raise node.error(f"{path}.points", f"a table setpoint holds at most {TABLE_SIZE} "
                         f"points (the Scenario FMU's table size), got {len(points)}")
    times, values = [], []
    for i, point in enumerate(points):
        where = f"{path}.points.{i}"
        if not isinstance(point, list) or len(point) != 2:
            raise node.error(where, "each point is [time, position], e.g. [5 s, 1 m]")
        t = _q(node, where, point[0], "s")
        if times and t <= times[-1]:
            raise node.error(where, "table times must be strictly increasing")
        times.append(t)
        values.append(_q(node, where, point[1], "m"))
    return Setpoint("table", {}, tuple(times), tuple(values))


def override_value(value) -> tuple[Any, dict[str, int] | None]:
    """SI value and dimension exponents (pint names, e.g. ``{"[length]": 1}``) of one
    parameter override: a bool, an int, a float (dimensionless) or a quantity text
    (``"0.02 N*m*s/rad"``, ``"true"`` and ``"3"`` are accepted for CLI text too).
    Raises ``ValueError`` with a user-facing message."""
    if isinstance(value, bool) or isinstance(value, int):
        return value, None
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"not a finite value: {value!r}")
        return value, None
    if isinstance(value, str):
        text = value.strip()
        if text.lower() in ("true", "false"):
            return text.lower() == "true", None
        try:
            return int(text), None
        except ValueError:
            pass
        try:
            q = units.ureg.Quantity(text)   # pint's registry, built on first use
        except Exception:
            raise ValueError(f"not a quantity: '{value}' (write e.g. '0.02 N*m*s/rad')") \
                from None
        if not hasattr(q, "dimensionality"):
            return float(q), None
        base = q.to_base_units()
        dims = {k: int(v) if float(v).is_integer() else float(v)
                for k, v in dict(q.dimensionality).items() if v}
        value = float(base.magnitude)
        if not math.isfinite(value):
            raise ValueError(f"not a finite value: '{text}'")
        return value, dims
    raise ValueError(f"expected a number, a boolean or a quantity, got {value!r}")


def _parameter_value(node: Node, path: str, value):
    try:
        return override_value(value)
    except ValueError as exc:
        raise node.error(path, str(exc)) from None


def parse_scenario(node: Node, path: str = "scenario") -> Scenario:
    """Parse the scenario mapping found at dotted ``path`` of ``node`` (``""`` = the root).

    Raises :class:`InputError` with ``file:line`` for unknown keys, missing units, wrong
    dimensions, a non-positive duration or step, or an unknown scheme.
    """
    value = _mapping(node, path, _block(node, path), _TOP_KEYS)
    sub = (lambda key: f"{path}.{key}") if path else (lambda key: key)
    start, step, duration = _times(node, path, sub, value)
    scheme = normalise_scheme(value.get("scheme", DEFAULT_SCHEME),
                              lambda msg: node.error(sub("scheme"), msg))
    initial_state = _initial_state(node, sub, value)
    setpoint = _setpoint(node, sub("setpoint"), value["setpoint"]) if "setpoint" in value \
        else Setpoint()
    parameters, dims, lines = _parameters(node, sub, value)
    return Scenario(duration=duration, step=step, scheme=scheme, seed=_seed(node, sub, value),
                    initial_state=initial_state, setpoint=setpoint,
                    push=_push(node, sub, value, start, duration),
                    parameters=parameters, start=start, file=node.file,
                    parameter_dims=dims, parameter_lines=lines)


def _block(node: Node, path: str):
    """The value at dotted ``path`` of ``node`` (``{}`` for an empty block)."""
    value = node.value
    if path:
        for part in path.split("."):
            if not isinstance(value, dict) or part not in value:
                raise node.error(path.rpartition(".")[0], f"missing '{part}' block")
            value = value[part]
    return value if value is not None else {}


def _times(node: Node, path: str, sub, value) -> tuple[float, float, float]:
    """(start, step, duration) [s], checked against the log's limits and the time grid's
    rules (:mod:`verifier.timegrid`)."""
    if "duration" not in value:
        raise node.error(path, "missing 'duration' (e.g. 'duration: 30 s')")
    duration = _q(node, sub("duration"), value["duration"], "s")
    start = _q(node, sub("start"), value["start"], "s") if "start" in value else 0.0
    step = _q(node, sub("step"), value["step"], "s") if "step" in value else DEFAULT_STEP
    if not 0.0 <= start <= MAX_START:
        # the log stamps messages in unsigned nanoseconds, and beyond MAX_START the grid
        # start + k step would lose the step's precision
        raise node.error(sub("start"), f"start must be between 0 s and {MAX_START:g} s, "
                         f"got {start:g} s")

    def fail(key: str, message: str) -> InputError:
        return node.error(sub(key), message)

    check_positive(step, duration, fail, FILE_WORDING)
    if start + duration > MAX_STOP:
        raise node.error(sub("duration"), f"the run would end at {start + duration:g} s, after "
                         f"the latest stop time {MAX_STOP:g} s a log can stamp")
    check_steps(step, duration, fail)
    return start, step, duration


def _seed(node: Node, sub, value) -> int:
    seed = value.get("seed", 1)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 31:
        raise node.error(sub("seed"), f"seed must be an integer in [0, 2^31), got {seed!r}")
    return seed


def _initial_state(node: Node, sub, value) -> dict[str, float]:
    initial_state: dict[str, float] = {}
    if "initial_state" in value:
        block = _mapping(node, sub("initial_state"), value["initial_state"], STATE_UNITS)
        for key, unit in STATE_UNITS.items():
            if key in block:
                initial_state[key] = _q(node, sub(f"initial_state.{key}"), block[key], unit)
    return initial_state


def _push(node: Node, sub, value, start: float, duration: float) -> Push | None:
    if "push" not in value or value["push"] is None:
        return None
    block = _mapping(node, sub("push"), value["push"], ("time", "force", "duration"))
    for key in ("time", "force", "duration"):
        if key not in block:
            raise node.error(sub("push"), f"push needs 'time', 'force' and 'duration' "
                             f"(missing '{key}')")
    push = Push(time=_q(node, sub("push.time"), block["time"], "s"),
                force=_q(node, sub("push.force"), block["force"], "N"),
                duration=_q(node, sub("push.duration"), block["duration"], "s"))
    if push.duration <= 0:
        raise node.error(sub("push.duration"), "push duration must be positive")
    if not start <= push.time < start + duration:
        raise node.error(sub("push.time"), f"the push at {push.time:g} s is outside the "
                         f"run [{start:g} s, {start + duration:g} s)")
    return push


def _parameters(node: Node, sub, value):
    """(SI values, dimensions, source lines) of the ``parameters:`` overrides."""
    parameters: dict[str, Any] = {}
    dims: dict[str, dict | None] = {}
    lines: dict[str, int | None] = {}
    if "parameters" in value and value["parameters"] is not None:
        block = value["parameters"]
        if not isinstance(block, dict):
            raise node.error(sub("parameters"), "expected a mapping 'component.variable: value'")
        for name, raw in block.items():
            where = sub(f"parameters.{name}")
            if name.count(".") < 1 or not all(name.split(".", 1)):
                raise node.error(where, f"parameter '{name}' must be 'component.variable'")
            parameters[name], dims[name] = _parameter_value(node, where, raw)
            lines[name] = node.line(where)
    return parameters, dims, lines


def normalise_scheme(scheme, error=None) -> str:
    """The name of a scheme of :mod:`verifier.master.schemes` from user spellings (``gs``,
    ``Gauss_Seidel``...)."""
    return scheme_named(scheme, error).name


def load_scenario_file(path: str | Path) -> Scenario:
    """Load a YAML file whose top level has a ``scenario:`` block (other keys are ignored,
    so a requirements file works too). The file text is kept in ``Scenario.text``."""
    path = Path(path)
    text = read_text_file(path)
    node = load_yaml_text(text, str(path))
    if not isinstance(node.value, dict) or "scenario" not in node.value:
        raise InputError("missing top-level 'scenario:' block", file=str(path), line=1)
    scenario = parse_scenario(node, "scenario")
    return _with(scenario, text=text)


def scenario_from_text(text: str, file: str = "<scenario>") -> Scenario:
    """Parse YAML ``text`` with a top-level ``scenario:`` block (tests, API users)."""
    node = load_yaml_text(text, file)
    if not isinstance(node.value, dict) or "scenario" not in node.value:
        raise InputError("missing top-level 'scenario:' block", file=file, line=1)
    return _with(parse_scenario(node, "scenario"), text=text)


def _with(scenario: Scenario, **changes) -> Scenario:
    from dataclasses import replace
    return replace(scenario, **changes)


__all__ = ["Scenario", "Setpoint", "Push", "parse_scenario", "load_scenario_file",
           "scenario_from_text", "scenario_parameters", "did_you_mean", "override_value", "normalise_scheme",
           "SCHEMES", "STATE_UNITS", "SETPOINT_KINDS"]


# --------------------------------------------------------------------------------------
# scenario -> FMU parameters

#: setpoint kind -> Integer code of the Scenario FMU's ``setpoint_kind`` parameter
SETPOINT_CODES = {"constant": 0, "step": 1, "sine": 2, "ramp": 3, "table": 4}
#: maximum number of table points the Scenario FMU holds (fmus/scenario/spec.py)
TABLE_SIZE = 64


def scenario_parameters(scenario: Scenario) -> dict[str, Any]:
    """FMU parameter values (``component.variable`` -> SI value) that make the Scenario,
    Plant and Sensors FMUs reproduce ``scenario``: the setpoint and push descriptions of
    ``Scenario.fmu`` (see ``fmus/scenario/spec.py``), the plant's initial state
    (``plant.x_t0``...) and the sensor noise ``sensors.seed``. The explicit
    ``scenario.parameters`` overrides come last and win.
    """
    sp = scenario.setpoint
    p = sp.params
    out: dict[str, Any] = {"scenario.setpoint_kind": SETPOINT_CODES[sp.kind]}
    if sp.kind == "constant":
        out["scenario.value"] = p["value"]
    elif sp.kind == "step":
        out.update({"scenario.step_time": p["time"], "scenario.initial": p["initial"],
                    "scenario.final": p["final"]})
    elif sp.kind == "sine":
        out.update({"scenario.amplitude": p["amplitude"], "scenario.period": p["period"],
                    "scenario.offset": p["offset"], "scenario.phase": p["phase"]})
    elif sp.kind == "ramp":
        out.update({"scenario.ramp_start": p["start"], "scenario.slope": p["slope"],
                    "scenario.initial": p["initial"]})
    elif sp.kind == "table":
        if len(sp.times) > TABLE_SIZE:
            raise InputError(f"a table setpoint holds at most {TABLE_SIZE} points, got "
                             f"{len(sp.times)}", file=scenario.file,
                             field="scenario.setpoint.points")
        out["scenario.table_n"] = len(sp.times)
        for i, (t, x) in enumerate(zip(sp.times, sp.values), start=1):
            out[f"scenario.table_t_{i}"] = t
            out[f"scenario.table_x_{i}"] = x
    push = scenario.push
    out.update({"scenario.push_time": push.time if push else 0.0,
                "scenario.push_amplitude": push.force if push else 0.0,
                "scenario.push_duration": push.duration if push else 0.0})
    for key, value in scenario.initial_state.items():
        out[f"plant.{key}0"] = value
    out["sensors.seed"] = scenario.seed
    out.update(scenario.parameters)
    return out
