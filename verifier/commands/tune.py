"""``verify tune FILES... --vary design.x_max [--vary ...] [--budget N] [--seed S]
--out DESIGN.yaml``: the design inputs that maximise the smallest normalised margin over
every requirement, sweep point and search of the files (:mod:`verifier.search.tune`).

Writes ``DESIGN.yaml`` (the best design block, for ``verify FILES --design DESIGN.yaml``)
and ``tuning.json`` beside it: objective_before/after, the per-requirement margins before and
after, and every evaluation. Exit code 0 when the tuned design passes every file, 1 when it
does not, 2 on bad input or a tool error, 130 when interrupted (the files hold the
evaluations that finished).
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

from ..errors import InputError


def add_arguments(parser) -> None:
    """Adds the options of ``verify tune`` to ``parser``."""
    parser.add_argument("paths", nargs="+", metavar="FILE",
                        help="requirement files (YAML) or folders of them")
    parser.add_argument("--vary", action="append", required=True, metavar="design.INPUT",
                        help="a design input to tune: design.x_max (every entry), "
                        "design.x_max.0 (one entry), design.u_max, design.R_v (process "
                        "noise), ...; optional bounds '=LOW..HIGH' with units (default: a "
                        "factor of 4 either way of the default)")
    parser.add_argument("--budget", type=int, default=24, metavar="N",
                        help="design evaluations, the default design included (default 24); "
                        "each runs every file in full")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed (default 0)")
    parser.add_argument("--out", required=True, metavar="DESIGN.yaml",
                        help="the tuned design file to write (tuning.json goes beside it)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="parallel simulations (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="address of an existing Dask scheduler (default: "
                        "$DASK_SCHEDULER_ADDRESS, else an embedded cluster of --jobs workers)")


def run(args) -> int:
    """Tunes the design inputs of ``--vary`` on the requirement files of ``args`` and writes the
    tuned design file plus tuning.json; returns the exit status."""
    from ..requirements.loader import load_requirement_file
    from ..requirements.signals import default_catalog
    from ..report.results import write_json
    from ..search.tune import evaluate_design, parse_vary, tune, write_design_file
    from ..executor import Executor
    from .check import _Progress, _files

    if args.budget < 1:
        raise InputError(f"must be at least 1, got {args.budget}", field="--budget")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"must be at least 1, got {args.jobs}", field="--jobs")
    if args.seed < 0:
        raise InputError(f"must not be negative, got {args.seed}", field="--seed")
    out = Path(args.out)
    if out.is_dir():
        raise InputError("is a folder; give the design file to write (DESIGN.yaml)",
                         file=str(out), field="--out")
    box = parse_vary(args.vary)
    files = [load_requirement_file(f) for f in _files(args.paths)]
    for rf in files:
        rf.bind(default_catalog(rf.system))
    progress = _Progress(sys.stderr.isatty())
    command = "verify tune " + " ".join(shlex.quote(a) for a in sys.argv[2:]) \
        if len(sys.argv) > 2 and sys.argv[1] == "tune" else "verify tune"

    def write(result):   # after every evaluation: a stopped run keeps what it found
        write_design_file(out, result, [rf.path for rf in files], command)
        data = result.to_dict()
        data["files"] = [rf.path for rf in files]
        data["design_file"] = str(out)
        write_json(out.parent / "tuning.json", data)

    executor = Executor(jobs=args.jobs, scheduler=args.scheduler)   # one for every candidate
    try:
        result = tune(lambda design: evaluate_design(files, design, executor=executor,
                                                     progress=progress),
                      box, budget=args.budget, seed=args.seed, say=progress,
                      checkpoint=write)
    finally:
        progress.close()
        executor.close()
    write(result)
    b, a = result.before, result.after
    print(f"objective (smallest normalised margin): {b.objective:+.4f} default -> "
          f"{a.objective:+.4f} tuned (evaluation {result.best + 1} of "
          f"{len(result.evaluations)})")
    print(f"  design: {json.dumps(a.design, ensure_ascii=False)}")
    print(f"  tuned design {'passes' if a.passed else 'does NOT pass'} every file")
    print(f"  wrote {out} and {out.parent / 'tuning.json'}")
    if not result.complete:
        print("interrupted: the files hold the evaluations that finished", file=sys.stderr)
        return 130
    return 0 if a.passed else 1
