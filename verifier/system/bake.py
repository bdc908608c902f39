"""Bake parameter values into the project's FMUs as their start values: each FMU whose
parameters change is rebuilt from its spec with those values compiled in (same equations,
same binary code, other defaults), so an SSP engine that does not apply SSV parameter sets
still runs the intended values (see :mod:`verifier.master.export`)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from ..errors import ToolError
from .variables import read_variables


def _parse_start(var, text: str):
    if var.type == "Boolean":
        return text in ("true", "1")
    if var.type == "Integer":
        return int(text)
    return float(text)


def bake_start_values(fmus: dict[str, Path], values: dict[str, Any],
                      out_dir: Path) -> dict[str, Path]:
    """Rebuild the project FMUs (``{"Plant": path, ...}``) whose parameter start values differ
    from ``values`` (``component.variable`` -> value in the FMU's units), keeping every other
    start value of the given FMU. Unchanged FMUs are returned as they are."""
    from ..fmubuild.builder import MODELS, build_fmu, model_spec, resolve_design, resolve_vehicle

    vehicle = resolve_vehicle(None)
    design = None
    out: dict[str, Path] = {}
    for model, path in fmus.items():
        inst = MODELS[model].instance
        current = {v.name: _parse_start(v, v.start) for v in read_variables(path).values()
                   if v.causality == "parameter" and v.start is not None}
        wanted = dict(current)
        for key, value in values.items():
            comp, _, var = key.partition(".")
            if comp == inst and var in wanted:
                wanted[var] = value
        if wanted == current:
            out[model] = path
            continue
        if model == "Controller" and design is None:
            design = resolve_design(vehicle, None)
        spec = model_spec(model, vehicle, design if model == "Controller" else None)
        names = {v.name for v in spec.variables if v.causality == "parameter"}
        if names != set(current):
            raise ToolError(f"{Path(path).name} does not match the FMU spec of this tool "
                            "version; cannot bake start values (rebuild with verify build)")
        variables = []
        for v in spec.variables:
            if v.causality == "parameter":
                value = wanted[v.name]
                value = {"Real": float, "Integer": int, "Boolean": bool}[v.type](value)
                v = replace(v, start=value)
            variables.append(v)
        spec = replace(spec, variables=tuple(variables))
        spec.check()
        out_dir.mkdir(parents=True, exist_ok=True)
        out[model] = build_fmu(spec, MODELS[model].source_dir, out_dir)
    return out
