"""``verify falsify FILE.yaml [--budget N] [--trials K] [--seed S] [--out DIR]``.

Searches the box of the file's ``falsify:`` block for a run that violates one of its
requirements (:mod:`verifier.search.falsify`), then re-runs the counterexample (or, when
none was found, the run closest to one) with its log and plots and writes the file's four
reports with a ``falsification`` object and the margin-against-simulations plot.
``--compare`` also runs the uniform random baseline with the same budget and trials.

Exit code: 1 when a counterexample was found, 0 when every trial spent its budget without
one ("not falsified within N simulations", not a proof), 2 on bad input or a tool error,
130 when interrupted (the report then holds the trials that finished).
"""

from __future__ import annotations

import sys
from pathlib import Path

from ..errors import InputError


def add_arguments(parser) -> None:
    """Adds the options of ``verify falsify`` to ``parser``."""
    parser.add_argument("file", metavar="FILE.yaml", help="requirement file with a 'falsify:' "
                        "block")
    parser.add_argument("--budget", type=int, metavar="N",
                        help="simulations per trial (default: the block's, else 300)")
    parser.add_argument("--trials", type=int, metavar="K",
                        help="independent trials (default: the block's, else 1)")
    parser.add_argument("--seed", type=int, metavar="S", help="seed of the search "
                        "(default: the block's, else 0)")
    parser.add_argument("--method", choices=("cma", "random"),
                        help="search method (default: the block's, else cma)")
    parser.add_argument("--compare", action="store_true",
                        help="also run uniform random sampling with the same budget and "
                        "trials, and report both")
    parser.add_argument("--out", metavar="DIR", help="report folder (default: "
                        "reports/<file stem>-falsify)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="parallel simulations (default: all cores)")
    parser.add_argument("--early-stop", default="final", choices=("final", "verdicts", "off"),
                        help="a simulation stops once every verdict is decided: final "
                        "(default: only when every margin is final too, so no robustness "
                        "changes), verdicts (a violated bound then reports the margin up to "
                        "the stop, so the robustness values change), off")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="address of an existing Dask scheduler (default: "
                        "$DASK_SCHEDULER_ADDRESS, else an embedded cluster of --jobs workers)")


def _positive(value, option):
    if value is not None and value < 1:
        raise InputError(f"must be at least 1, got {value}", field=option)


def run(args) -> int:
    """Searches for a counterexample to the requirement file of ``args`` and writes the
    falsification report; returns the exit status (1 when falsified)."""
    from ..report import write_falsification_reports, write_partial_falsification
    from ..requirements.loader import load_requirement_file
    from ..requirements.runs import FileOutcome, resolve_system, run_points
    from ..requirements.signals import default_catalog
    from ..search.batch import RunPathEvaluator
    from ..search.falsify import falsify
    from ..executor import Executor
    from .check import _Progress, _check_out

    for value, option in ((args.budget, "--budget"), (args.trials, "--trials"),
                          (args.jobs, "--jobs")):
        _positive(value, option)
    if args.seed is not None and args.seed < 0:
        raise InputError(f"must not be negative, got {args.seed}", field="--seed")
    path = Path(args.file)
    if not path.is_file():
        raise InputError("no such file", file=str(path))
    rf = load_requirement_file(path)
    rf.early_stop = args.early_stop
    if rf.falsify is None:
        raise InputError("the file has no 'falsify:' block (the inputs to vary, with their "
                         "bounds)", file=str(path), line=1, field="falsify")
    spec = rf.falsify
    out = Path(args.out) if args.out else Path("reports") / f"{rf.stem}-falsify"
    _check_out(out)
    rf.bind(default_catalog(rf.system))
    ssp = resolve_system(rf)
    progress = _Progress(sys.stderr.isatty())
    # one cluster for every trial and generation: starting one per batch costs seconds
    executor = Executor(jobs=args.jobs, scheduler=args.scheduler)

    def evaluator_for(method, trial):
        done = [0]

        def tick(outcome):
            done[0] += 1
            progress(f"{method} trial {trial + 1}: run {done[0]} "
                     f"{'pass' if outcome.passed else 'FAIL'}")
        return RunPathEvaluator(rf, jobs=args.jobs, only=spec.requirements, ssp=ssp,
                                progress=tick, prefix=f"{method}-{trial + 1}",
                                executor=executor)

    interrupted = False
    try:
        camp = falsify(evaluator_for, spec, method=args.method, budget=args.budget,
                       trials=args.trials, seed=args.seed, say=progress)
        interrupted = not camp.complete
        baseline = None
        if args.compare and not interrupted:
            other = "random" if camp.method == "cma" else "cma"
            baseline = falsify(evaluator_for, spec, method=other, budget=args.budget,
                               trials=args.trials, seed=args.seed, say=progress)
            interrupted = not baseline.complete
        result = camp.to_dict()
        result["baseline"] = None if baseline is None else baseline.to_dict()
        best = camp.best
        if best is None:   # interrupted before the first trial finished
            print("interrupted before a trial finished: no report", file=sys.stderr)
            return 130
        if interrupted:   # no new simulation after Ctrl-C: the statistics of what finished
            write_partial_falsification(rf, result, out)
            print(f"interrupted: {out}/results.json and report.md hold the trials that "
                  "finished", file=sys.stderr)
            return 130
        # the best point again, with its log and every requirement's plot, for the report
        rerun = run_points(rf, [("counterexample" if not best["passed"] else "closest",
                                 best["parameters"], str(out / "runs" / "best.mcap"))],
                           jobs=1, ssp=ssp, keep_plots=True)[0]
    finally:
        progress.close()
        executor.close()
    outcome = FileOutcome(rf, rerun, [], None)
    res = write_falsification_reports(outcome, result, out)
    _print(res, out)
    return 1 if camp.falsified else 0


def _print(res: dict, out: Path) -> None:
    f = res["falsification"]
    lines = [f"{'FALSIFIED' if f['falsified'] else 'NOT FALSIFIED'} {res['file']}: "
             f"{f['verdict']}"]
    for c in [f] + ([f["baseline"]] if f.get("baseline") else []):
        mean = "—" if c["mean_simulations"] is None else f"{c['mean_simulations']:.1f}"
        med = "—" if c["median_simulations"] is None else f"{c['median_simulations']:g}"
        lines.append(f"  {c['optimizer']}: {c['falsified']}/{c['trials']} trials falsified, "
                     f"mean {mean} / median {med} simulations, per trial {c['simulations']}")
    b = f["best"]
    what = "counterexample" if not b["passed"] else "closest run"
    params = ", ".join(f"{k} = {v}" for k, v in b["parameters"].items())
    lines.append(f"  {what}: {params} (robustness {b['robustness']:+.4g}; log {res['log']})")
    lines.append(f"  reports: {out}/index.html, report.md, junit.xml, results.json")
    print("\n".join(lines), flush=True)
