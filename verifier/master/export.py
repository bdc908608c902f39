"""Export the closed loop, optionally with a scenario baked in, as a stand-alone SSP 1.0.

The scenario's setpoint and push are parameters of ``Scenario.fmu``, its initial state and
seed parameters of the plant and sensors, so the package holds the whole run: any SSP engine
(ecos, fmpy.ssp, ...) reproduces it without this tool.

Engines differ in how they apply parameter values: ecos applies an SSV parameter set only
when asked (``--parameterSet default``) and ``fmpy.ssp.simulate_ssp`` never reads the SSD's
parameter bindings. So :func:`export_scenario_ssp` also *bakes* the values in by default:
each FMU whose parameters change is rebuilt from its spec with those values as compiled-in
start values (same equations, same binary code, other defaults). The package then gives the
same run with or without its SSV files being applied.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..scenario import Scenario, load_scenario_file, scenario_parameters
from ..system import closed_loop
from ..system.bake import bake_start_values
from ..system.ssp_read import read_ssp


def export_ssp(fmus: dict[str, Path], out_path: str | Path,
               parameters: dict[str, Any] | None = None, *, scenario: Scenario | None = None,
               start_time: float | None = None, stop_time: float | None = None) -> Path:
    """Write the closed loop of ``fmus`` (``{"Plant": path, ...}`` as returned by
    ``verifier.fmubuild.build_fmus``) to ``out_path``.

    ``parameters`` (``component.variable`` -> SI value) become SSV parameter values;
    ``scenario`` adds :func:`verifier.scenario.scenario_parameters` (setpoint, push, initial
    state, seed, its overrides) and sets the DefaultExperiment to its start/stop time.
    """
    values: dict[str, Any] = {}
    if scenario is not None:
        values.update(scenario_parameters(scenario))
        start_time = scenario.start if start_time is None else start_time
        stop_time = scenario.stop if stop_time is None else stop_time
    values.update(parameters or {})
    return closed_loop.export_ssp(fmus, out_path, values or None,
                                  start_time=0.0 if start_time is None else start_time,
                                  stop_time=10.0 if stop_time is None else stop_time)


def export_scenario_ssp(scenario: Scenario | str | Path, out_path: str | Path, *,
                        ssp: str | Path | None = None,
                        parameters: dict[str, Any] | None = None, bake: bool = True) -> Path:
    """Re-package the closed loop of ``ssp`` (default: the project's) with ``scenario``.

    The parameter values already bound in ``ssp`` are kept unless the scenario or
    ``parameters`` change them. ``bake``: also compile the values into the FMUs' start
    values (see the module docstring).
    """
    from .run import default_ssp

    if not isinstance(scenario, Scenario):
        scenario = load_scenario_file(scenario)
    base = Path(ssp) if ssp is not None else default_ssp()
    tmp = Path(tempfile.mkdtemp(prefix="verifier-export-"))
    try:
        system = read_ssp(base, tmp)
        fmus = {}
        for name, comp in system.components.items():
            if name not in closed_loop.COMPONENTS:
                raise InputError(f"component '{name}' is not part of the closed loop; only the "
                                 "project's system can be re-exported with a scenario",
                                 file=str(base))
            # by model name: the plant component is Plant or PlantHiFi (system: hifi)
            fmus[closed_loop.component_model({name: comp.fmu_path}, name)] = comp.fmu_path
        loop = closed_loop.system_of(fmus)
        values = {f"{c.name}.{p.name}": p.value for c in system.components.values()
                  for p in c.parameters.values()}
        values.update(scenario_parameters(scenario))
        values.update(_si_overrides(parameters or {}))
        if bake:
            fmus = bake_start_values(fmus, values, tmp / "baked")
        return closed_loop.export_ssp(fmus, out_path, values, start_time=scenario.start,
                                      stop_time=scenario.stop, system=loop)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _si_overrides(parameters: dict[str, Any]) -> dict[str, Any]:
    """CLI/API overrides (numbers, booleans or quantity text) as SI values."""
    from ..scenario import override_value

    out = {}
    for key, raw in parameters.items():
        try:
            out[key] = override_value(raw)[0]
        except ValueError as exc:
            raise InputError(str(exc), field=key) from None
    return out
