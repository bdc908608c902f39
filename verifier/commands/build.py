"""``verify build``: generate, compile and package the FMUs of the closed loop, and write the
SSPs of the closed loops next to them: ``BalancingRobot.ssp`` (Plant) and
``BalancingRobotHiFi.ssp`` (PlantHiFi) when their FMUs are built."""

from __future__ import annotations

from pathlib import Path

from ..fmubuild import MODELS, build_fmus
from ..fmubuild.compiler import CROSS_INSTALL, PLATFORMS, resolve_platforms
from ..design import DesignInputs, design_controller
from .options import positive_quantity
from ..vehicle import load_vehicle


def add_arguments(parser) -> None:
    """Adds the options of ``verify build`` to ``parser`` (``--period`` with its unit,
    e.g. '1 ms')."""
    parser.add_argument("--vehicle", metavar="FILE", help="vehicle parameter file (YAML with "
                        "units); default: the nominal vehicle of the paper")
    parser.add_argument("--out", metavar="DIR", default="fmus/build",
                        help="output folder (default: fmus/build)")
    parser.add_argument("--period", default="1 ms", help="controller sample period of the "
                        "design whose gains become the Controller's start values (default: 1 ms)")
    parser.add_argument("--only", metavar="NAME", action="append", choices=list(MODELS),
                        help="build only this FMU (repeatable): " + ", ".join(MODELS))
    parser.add_argument("--platforms", metavar="LIST", default=None,
                        help="FMI 2.0 platform folders to put binaries in, comma-separated: "
                        f"{', '.join(PLATFORMS)}, or all (default: this machine's only, "
                        "linux64 on Linux); the others are cross-compiled with zig cc and need "
                        f"`{CROSS_INSTALL}`")


def run(args) -> int:
    """Builds the FMUs (and the SSPs when every component is built) for ``args``; returns the
    exit status."""
    platforms = resolve_platforms(args.platforms, field="--platforms") \
        if args.platforms is not None else None
    vehicle = load_vehicle(args.vehicle)
    period = positive_quantity(args.period, "s", "--period")
    models = args.only or list(MODELS)
    design = design_controller(vehicle, DesignInputs(period=period)) \
        if "Controller" in models else None
    paths = build_fmus(vehicle, design, args.out, models=models, platforms=platforms)
    for name, path in paths.items():
        print(f"{name}: {path}")
    from ..system.closed_loop import SYSTEMS, closed_loop_parameters, export_ssp
    for system, (name, plant) in SYSTEMS.items():
        if not {plant, "Sensors", "Controller", "Scenario"} <= set(paths):
            continue
        # the closed loop (default: Plant, hifi: PlantHiFi), every parameter value (vehicle
        # physics, sensor specs, design gains) as SSV
        ssp = export_ssp(paths, Path(args.out) / f"{name}.ssp",
                         closed_loop_parameters(paths, system), system=system)
        print(f"System: {ssp}")
    return 0
