"""``verify compare BASELINE.mcap RUN.mcap``: a run against a baseline run, within tolerances.

Every Real signal both logs have (or those of ``--signals``) is compared as described in
:mod:`verifier.compare`; the largest difference per signal is printed and, in ``--out``
(default ``reports/compare-<run>``), written to ``report.md`` and ``compare.json`` with one
plot per signal (baseline, run, tolerance band, difference).

Exit code: 0 every signal within tolerance, 1 one outside, 2 invalid input.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError
from ..names import did_you_mean
from ..units import UnitParseError, parse_quantity, ureg


def add_arguments(parser) -> None:
    """Adds the arguments of ``verify compare`` to ``parser`` (tolerances with their units,
    e.g. '1 mm', '10 ms')."""
    parser.add_argument("baseline", metavar="BASELINE.mcap", help="the reference run")
    parser.add_argument("run", metavar="RUN.mcap", help="the run to compare with it")
    parser.add_argument("--signals", metavar="A,B", action="append",
                        help="signals to compare, comma-separated or repeated (default: every "
                        "Real signal both logs have)")
    parser.add_argument("--abs-tol", metavar="[SIGNAL=]Q", action="append", default=[],
                        help="absolute tolerance with its unit, e.g. '1 mm' (every signal of "
                        "that dimension) or 'plant.theta=0.1 deg' (repeatable; default 0)")
    parser.add_argument("--rel-tol", metavar="X", default="0",
                        help="relative tolerance, a fraction of |baseline| ('0.01' or '1 %%'; "
                        "default 0)")
    parser.add_argument("--time-tol", metavar="T", default="0 s",
                        help="time tolerance allowing lead and lag, e.g. '10 ms' (default 0 s)")
    parser.add_argument("--out", metavar="DIR", help="report folder (default: "
                        "reports/compare-<run file stem>)")


def _rel(text: str) -> float:
    try:
        value = float(ureg.Quantity(text.strip()).to("dimensionless").magnitude)
    except Exception:
        raise InputError(f"expected a fraction such as 0.01 or '1 %', got {text!r}",
                         field="--rel-tol") from None
    if not 0 <= value:
        raise InputError(f"must not be negative, got {text!r}", field="--rel-tol")
    return value


def _abs_tols(specs: list[str], signals: dict) -> dict[str, float]:
    """Signal -> absolute tolerance in the signal's unit."""
    from ..requirements.signals import fmi_unit_to_pint
    out: dict[str, float] = {}
    general = []
    for spec in specs:
        name, eq, q = spec.partition("=")
        if eq and name.strip() in signals:
            name = name.strip()
            unit = fmi_unit_to_pint(signals[name].unit) or ""
            try:
                out[name] = parse_quantity(q.strip(), unit)
            except UnitParseError as exc:
                raise InputError(f"{name}: {exc}", field="--abs-tol") from None
        elif eq and "." in name:
            raise InputError(f"unknown signal '{name.strip()}'"
                             f"{did_you_mean(name.strip(), signals)}", field="--abs-tol")
        else:
            try:
                general.append(ureg.Quantity(spec.strip()))
            except Exception:
                raise InputError(f"not a quantity: {spec!r} (e.g. '1 mm' or "
                                 "'plant.theta=0.1 deg')", field="--abs-tol") from None
    for name, sig in signals.items():
        if name in out:
            continue
        unit = fmi_unit_to_pint(sig.unit) or "dimensionless"
        for q in general:
            if q.dimensionality == ureg.Quantity(1.0, unit).dimensionality:
                out[name] = float(q.to(unit).magnitude)
    for q in general:
        if not any(ureg.Quantity(1.0, fmi_unit_to_pint(s.unit) or "dimensionless")
                   .dimensionality == q.dimensionality for s in signals.values()):
            raise InputError(f"'{q}' matches no compared signal's dimension",
                             field="--abs-tol")
    return out


def run(args) -> int:
    """Compares the signals of two MCAP logs within the tolerances of ``args``; returns the
    exit status (non-zero when a signal differs)."""
    from ..compare import compare_signal, comparable_signals, figure
    from ..log import read_log

    base, new = read_log(args.baseline), read_log(args.run)
    names = comparable_signals(base.signals, new.signals)
    if args.signals:
        wanted = [s.strip() for spec in args.signals for s in spec.split(",") if s.strip()]
        for s in wanted:
            for log, path in ((base, args.baseline), (new, args.run)):
                if s not in log.signals:
                    raise InputError(f"no signal '{s}' in this log"
                                     f"{did_you_mean(s, log.signals)}", file=path,
                                     field="--signals")
        names = wanted
    if not names:
        raise InputError("the two logs have no Real signal in common", file=args.run)
    try:
        time_tol = parse_quantity(args.time_tol, "s")
    except UnitParseError as exc:
        raise InputError(str(exc), field="--time-tol") from None
    if time_tol < 0:
        raise InputError("must not be negative", field="--time-tol")
    rel = _rel(args.rel_tol)
    abs_tols = _abs_tols(args.abs_tol, {n: base.signals[n] for n in names})
    results = [compare_signal(n, base.signals[n], new.signals[n], abs_tol=abs_tols.get(n, 0.0),
                              rel_tol=rel, time_tol=time_tol) for n in names]
    out = Path(args.out) if args.out else Path("reports") / f"compare-{Path(args.run).stem}"
    out.mkdir(parents=True, exist_ok=True)
    results.sort(key=lambda c: (c.margin is None, c.margin if c.margin is not None else 0))
    lines = [f"# Comparison of `{args.run}` with the baseline `{args.baseline}`", "",
             f"{sum(c.passed for c in results)}/{len(results)} signals within tolerance "
             f"(relative {rel:g}, time ±{time_tol:g} s). Smallest margin first.", "",
             "| signal | verdict | largest difference | margin | worst at | tolerance |",
             "|---|---|---|---|---|---|"]
    for c in results:
        fmt = (lambda x: "—" if x is None else f"{x:.6g} {c.unit}".rstrip())  # noqa: E731
        worst = "—" if c.worst_time is None else f"{c.worst_time:.4f} s"
        lines.append(f"| `{c.name}` | {'pass' if c.passed else '**FAIL**'} | "
                     f"{fmt(c.max_difference)} | {fmt(c.margin)} | {worst} | "
                     f"abs {c.abs_tol:.6g} {c.unit}, rel {c.rel_tol:g} |".replace("  ", " "))
        if c.plot:
            png = f"{c.name}.png"
            figure(c, out / png)
            lines.append("")
            lines.append(f"![{c.name}]({png})")
            lines.append("")
        print(f"{'pass' if c.passed else 'FAIL'} {c.name}: largest difference "
              f"{fmt(c.max_difference)}, margin {fmt(c.margin)}"
              + ("" if c.worst_time is None else f" at t = {c.worst_time:.4f} s")
              + ("" if c.passed or c.margin is not None else f": {c.message}"))
    (out / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (out / "compare.json").write_text(json.dumps({
        "baseline": args.baseline, "run": args.run, "rel_tol": rel, "time_tol_s": time_tol,
        "passed": all(c.passed for c in results),
        "signals": [{"name": c.name, "unit": c.unit, "passed": c.passed, "margin": c.margin,
                     "max_difference": c.max_difference, "worst_time": c.worst_time,
                     "abs_tol": c.abs_tol, "message": c.message} for c in results]},
        indent=2) + "\n", encoding="utf-8")
    n_bad = sum(not c.passed for c in results)
    print(f"{len(results) - n_bad}/{len(results)} signals within tolerance; report in {out}/")
    return 0 if n_bad == 0 else 1
