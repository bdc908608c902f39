"""``verify simulate SCENARIO.yaml --log run.mcap``: one co-simulation run, logged to MCAP.

Exit codes: 0 when the run completed (or stopped because the vehicle fell, an event in the
log), 1 when an FMU returned Discard/Error/Fatal (one line on stderr; the log is still
valid and records the failure), 2 for bad input (nothing is written).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import InputError
from ..scenario import SCHEMES, load_scenario_file
from .options import positive_quantity


def add_arguments(parser) -> None:
    """Adds the options of ``verify simulate`` to ``parser`` (``--step`` and ``--duration`` with
    their units)."""
    parser.add_argument("scenario", metavar="SCENARIO.yaml",
                        help="YAML file with a top-level 'scenario:' block")
    parser.add_argument("--log", metavar="FILE.mcap",
                        help="MCAP log to write (default: <scenario name>.mcap)")
    parser.add_argument("--no-log", action="store_true", help="do not write a log")
    parser.add_argument("--ssp", metavar="FILE.ssp",
                        help="system to run (default: fmus/build/BalancingRobot.ssp, built "
                        "if missing)")
    parser.add_argument("--scheme", choices=SCHEMES, help="master algorithm (default: the "
                        "scenario's, else gauss-seidel)")
    parser.add_argument("--order", metavar="A,B,C",
                        help="explicit Gauss-Seidel order of the components")
    parser.add_argument("--set", metavar="COMP.VAR=VALUE", action="append", default=[],
                        help="parameter override with unit, e.g. plant.b_w='0.02 N*m*s/rad' "
                        "(repeatable)")
    parser.add_argument("--step", metavar="TIME", help="communication step, e.g. '1 ms'")
    parser.add_argument("--duration", metavar="TIME", help="run length, e.g. '10 s'")
    parser.add_argument("--vehicle", metavar="FILE",
                        help="vehicle file whose parameters replace the FMUs' for this run")
    parser.add_argument("--kernel", choices=("c", "python"),
                        help="stepping loop: the compiled kernel (default) or the Python "
                        "reference loop (same calls, byte-identical log)")
    parser.add_argument("--export-ssp", metavar="FILE.ssp",
                        help="also write a stand-alone SSP of this scenario for other engines")


def _time(text: str | None, option: str) -> float | None:
    return None if text is None else positive_quantity(text, "s", option)


def parse_sets(items: list[str]) -> dict[str, str]:
    """``{'COMPONENT.VARIABLE': 'VALUE'}`` from the ``--set`` items (value text as given, its
    unit read later); refuses an item without '=' or a component."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not value.strip() or "." not in name:
            raise InputError(f"expected COMPONENT.VARIABLE=VALUE, got {item!r}", field="--set")
        out[name] = value.strip()
    return out


def run(args) -> int:
    """Simulates the scenario file of ``args`` and writes its MCAP log; returns the exit status."""
    from ..master import simulate

    scenario = load_scenario_file(args.scenario)
    overrides = parse_sets(args.set)
    step = _time(args.step, "--step")
    duration = _time(args.duration, "--duration")
    log = None if args.no_log else Path(args.log or Path(args.scenario).with_suffix(".mcap").name)
    if log is not None and log.suffix != ".mcap":
        raise InputError(f"the log must be an .mcap file, got {str(log)!r}", field="--log")
    order = args.order.split(",") if args.order else None
    # record=False: the log streams to disk and nothing per step is kept in memory, so
    # memory does not grow with the run length
    result = simulate(scenario, ssp=args.ssp, log=log, scheme=args.scheme, order=order,
                      parameters=overrides, step=step, duration=duration,
                      vehicle=args.vehicle, record=False, kernel=args.kernel)
    if args.export_ssp:
        from ..master import export_scenario_ssp

        export_scenario_ssp(scenario, args.export_ssp, ssp=args.ssp, parameters=overrides)
    where = f"; log {log}" if log is not None else ""
    if result.ok:
        extra = f" ({result.message})" if result.status != "completed" else ""
        print(f"{result.status}: {result.steps} steps of {result.step:g} s, {result.scheme} "
              f"[{', '.join(result.order)}], t = {result.end_time:g} s{extra}{where}")
        return 0
    print(f"error: {result.message}{where}", file=sys.stderr)
    return 1
