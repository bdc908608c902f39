"""A small facade for scripts: design, simulate, check and verify, with units throughout.

::

    import verifier
    from verifier import check

    design = verifier.controller_design(x_max=["2 cm", "20 deg", "1.51 cm/s", "1 rpm"])
    run = verifier.simulate({"duration": "6 s", "push": {"time": "1 s", "force": "3 N",
                                                         "duration": "0.1 s"}}, design=design)
    speed = check.always(run["plant.gearbox_speed_rpm"], below="110 rpm", absolute=True)
    print(speed.passed, speed.margin, speed.unit)          # True 33.9 rpm

Every physical value is a quantity with its unit (a string such as ``"2 cm"`` or a pint
quantity); :mod:`verifier.check` documents how the checks treat units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["controller_design", "simulate", "verify"]


def controller_design(vehicle=None, **inputs):
    """The LQG design (:class:`verifier.design.Design`) for ``vehicle`` (a Vehicle, a YAML
    path, or None for the paper's) with design inputs as quantities, as a requirement
    file's ``design:`` block takes them: ``x_max`` (4 values: x_t, theta, x_t_dot,
    theta_dot), ``u_max``, ``placement_pole``, ``period``, ``process_noise`` (4 values),
    ``accel_motion_std``. Unset inputs keep the paper's defaults."""
    from .design import design_controller
    from .design.inputs import design_inputs_from_mapping
    from .vehicle import Vehicle, load_vehicle

    v = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle)
    values = {k: (list(map(_text, x)) if isinstance(x, (list, tuple)) else _text(x))
              for k, x in inputs.items()}
    return design_controller(v, design_inputs_from_mapping(values, path="design"))


def _text(value):
    """A pint quantity (any registry) as text our parser reads; anything else unchanged."""
    if hasattr(value, "magnitude") and hasattr(value, "units"):
        return f"{value.magnitude!r} {value.units}"
    return value


def simulate(scenario: dict | str | Path | None = None, *, design=None, vehicle=None,
             log: str | Path | None = None, parameters: dict[str, Any] | None = None,
             ssp: str | Path | None = None):
    """Run the closed loop; returns :class:`verifier.master.RunResult`, whose
    ``run["plant.theta"]`` is a :class:`verifier.log.Signal` (values in the FMU's unit).

    ``scenario``: the ``scenario:`` block as a dict (quantities as strings, e.g.
    ``{"duration": "5 s", "initial_state": {"theta": "10 deg"}}``), YAML text holding a
    ``scenario:`` block, or the path of such a file; None: 10 s with default inputs.
    ``design``: a :func:`controller_design` (its gains are set on the Controller FMU);
    ``parameters``: ``component.variable`` overrides with units; ``log``: an MCAP file."""
    from .master import simulate as _simulate
    from .scenario import scenario_from_text

    if isinstance(scenario, dict):
        import yaml
        scenario = scenario_from_text(yaml.safe_dump({"scenario": _plain(scenario)},
                                                     allow_unicode=True), "<scenario>")
    elif isinstance(scenario, str) and "\n" in scenario:
        scenario = scenario_from_text(scenario, "<scenario>")
    return _simulate(scenario, design=design, vehicle=vehicle, log=log,
                     parameters=parameters, ssp=ssp)


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return _text(value)


def verify(requirements, out: str | Path | None = None, *, log: str | Path | None = None,
           jobs: int | None = None, reports: bool = True):
    """Verify a requirement file: ``requirements`` is its path, its YAML text, or a loaded
    :class:`verifier.requirements.RequirementFile`. Returns the
    :class:`verifier.requirements.FileOutcome` (``.passed``, ``.nominal.results``) and
    writes the four reports into ``out`` (default ``reports/<id>``) unless ``reports`` is
    False. ``log``: evaluate a recorded run instead of simulating."""
    from .report import write_file_reports
    from .requirements import RequirementFile, verify_file
    from .requirements.loader import load_requirement_file, requirement_file_from_text

    if isinstance(requirements, RequirementFile):
        rf = requirements
    elif isinstance(requirements, str) and "\n" in requirements:
        rf = requirement_file_from_text(requirements)
    else:
        rf = load_requirement_file(requirements)
    out_dir = Path(out) if out is not None else Path("reports") / rf.id
    outcome, info = verify_file(rf, out_dir, log=log, jobs=jobs)
    if reports:
        write_file_reports(outcome, out_dir, **info)
    return outcome
