"""``verify PATH... [--log RUN.mcap|RUN.csv] [--design DESIGN.yaml] [--out DIR] [--jobs N]``:
the main job.

Each requirement file is simulated on the FMU closed loop (or evaluated on a recorded log),
every requirement is judged with its margin, and the reports are written to
``reports/<file-stem>/``: index.html, report.md, junit.xml, results.json. A folder runs
every ``*.yaml`` in it and adds a combined summary in the output folder. With ``--log`` the
log's recorded scenario, run settings and parameter values are checked against the file;
each mismatch is reported and fails the file. The run logs go to ``<out>/runs/`` with their
whole-file SHA-256 in ``runs/SHA256SUMS``; the reports name each log by the SHA-256 of the
log without its wall-clock record, so a rerun gives byte-identical reports.

Exit code: 0 all pass (expected failures included), 1 any requirement fails or an item
marked ``expect: fail`` passes, 2 invalid input or a tool error.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ..errors import InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Adds the arguments of ``verify check`` to ``parser``."""
    parser.add_argument("paths", nargs="+", metavar="PATH",
                        help="requirement files (YAML) or folders of them")
    parser.add_argument("--log", metavar="RUN", help="evaluate this recorded run (.mcap from "
                        "'verify simulate', or .csv with a 'csv:' block in the file) instead of "
                        "simulating; only with a single requirement file")
    parser.add_argument("--out", metavar="DIR", help="report folder (default: reports/<file "
                        "stem>; with several files, DIR/<file stem> plus a summary in DIR)")
    parser.add_argument("--design", metavar="DESIGN", help="run every file with this design "
                        "file's LQG design inputs (YAML, e.g. requirements/designs/"
                        "validated.yaml) instead of the file's own design: block")
    parser.add_argument("--jobs", type=int, default=None, metavar="N",
                        help="worker processes of the embedded Dask cluster that runs sweep "
                        "points, searches and campaign samples (default: all cores; 1 runs "
                        "in this process)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="run on an existing Dask cluster (e.g. tcp://127.0.0.1:8786) "
                        "instead; default $DASK_SCHEDULER_ADDRESS. Its workers must see the "
                        "same paths")
    parser.add_argument("--samples", type=int, default=None, metavar="N",
                        help="override the sample count of the files' campaign blocks")
    parser.add_argument("--keep-logs", default="worst", choices=("none", "failed", "worst",
                                                                 "all"),
                        help="logs kept of sweep, search and campaign runs: none, failed, "
                        "worst (default: failed ones and the 5 of lowest margin per "
                        "requirement), all; the nominal run's log is always kept")
    parser.add_argument("--early-stop", default="final", choices=("final", "verdicts", "off"),
                        help="search and campaign runs that keep no log (--keep-logs none) stop "
                        "once every verdict is decided: final (default: only when every "
                        "margin is final too, so no reported number changes), verdicts (once "
                        "every verdict is: a violated bound then reports the margin up to the "
                        "stop), off")


def _files(paths: list[str]) -> list[Path]:
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(list(p.glob("*.yaml")) + list(p.glob("*.yml")))
            if not found:
                raise InputError("no requirement files (*.yaml) in this folder", file=str(p))
            out += found
        elif p.exists():
            out.append(p)
        else:
            raise InputError("no such file or folder", file=str(p))
    return out


def _check_out(base: Path) -> None:
    """The report folder can be made: it is not a file, nor under one."""
    for p in (base, *base.parents):
        if p.exists():
            if not p.is_dir():
                what = "is an existing file" if p == base else f"is under '{p}', a file"
                raise InputError(f"the report folder {what}, not a folder",
                                 file=str(base), field="--out")
            return


class _Progress:
    """A tqdm bar on a terminal (runs done of the total announced by :meth:`expect`, rate and
    ETA), plain lines otherwise (CI logs), at most one every 2 s for a long series."""

    def __init__(self, enabled_bar: bool):
        self.bar = None
        self._last = 0.0
        if enabled_bar:
            from tqdm import tqdm
            self.bar = tqdm(unit="run", leave=False, file=sys.stderr, dynamic_ncols=True)

    def expect(self, n: int) -> None:
        """``n`` more runs are coming (the bar's total and ETA include them)."""
        if self.bar is not None:   # runs already counted (the nominal one) plus the n to come
            self.bar.total = self.bar.n + n
            self.bar.refresh()

    def __call__(self, message: str, *, last: bool = True) -> None:
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_description_str(message[:60])
            return
        import time
        now = time.monotonic()
        if last or now - self._last >= 2.0:
            self._last = now
            print(message, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run(args) -> int:
    """Verifies the requirement files of ``args`` (simulated, or from ``--log``) and writes their
    reports; returns the exit status (non-zero when a requirement fails)."""
    from ..report import write_combined_reports, write_file_reports
    from ..requirements import verify_file
    from ..requirements.loader import load_requirement_file

    from ..log.timezero import time_zero
    time_zero()   # a malformed or out-of-range SOURCE_DATE_EPOCH is refused before any run
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, got {args.jobs}", field="--jobs")
    if args.samples is not None and args.samples < 1:
        raise InputError(f"--samples must be at least 1, got {args.samples}", field="--samples")
    files = _files(args.paths)
    if args.log and len(files) != 1:
        raise InputError("--log evaluates one requirement file; got "
                         f"{len(files)}", field="--log")
    loaded = [load_requirement_file(f) for f in files]   # all inputs checked before any run
    for rf in loaded:
        rf.early_stop = args.early_stop
    if args.design:
        from dataclasses import replace

        from ..design.designfile import load_design_file
        design = load_design_file(args.design)
        loaded = [replace(rf, design=design) for rf in loaded]
    stems = [rf.stem for rf in loaded]
    dup = {s for s in stems if stems.count(s) > 1}
    if dup:
        raise InputError(f"two requirement files share the stem '{sorted(dup)[0]}' (their "
                         "reports would overwrite each other)")
    single = len(loaded) == 1
    base = Path(args.out) if args.out else Path("reports")
    _check_out(base)
    from ..executor import Executor
    progress = _Progress(sys.stderr.isatty())
    all_results, links, failures = [], {}, []
    interrupted = False
    executor = Executor(jobs=args.jobs, scheduler=args.scheduler)
    try:
        for rf in loaded:
            out_dir = base if (single and args.out) else base / rf.stem
            started = time.time()
            outcome, info = verify_file(rf, out_dir, log=args.log, progress=progress,
                                        executor=executor, keep_logs=args.keep_logs,
                                        samples=args.samples)
            res = write_file_reports(outcome, out_dir, **info, started=started)
            failures += outcome.tool_failures()
            all_results.append(res)
            links[res["file"]] = str(Path(rf.stem) / "index.html") if not single else ""
            _print_file(res, out_dir, progress)
            if rf.falsify is not None:   # a block this command does not run: say so
                print(f"  falsify: not run here (its search needs 'verify falsify {rf.path}')",
                      flush=True)
            if not outcome.complete:   # Ctrl-C: what finished is reported, the rest skipped
                interrupted = True
                break
    finally:
        progress.close()
        executor.close()
    if not single:
        write_combined_reports(all_results, base, links)
        n = sum(r["verdict"] == "pass" for r in all_results)
        nx = sum(r["verdict"] == "xfail" for r in all_results)
        bad = len(all_results) - n - nx
        print(f"summary: {n}/{len(all_results)} files pass, {nx} expected failures, {bad} "
              f"failing; combined report in {base}/")
    if interrupted:
        print("interrupted: the report holds the runs that finished (marked incomplete)",
              file=sys.stderr)
        return 130
    if failures:   # reports are written, but the verdicts rest on a failed tool
        print(f"error: {failures[0]}" + (f" (and {len(failures) - 1} more)"
                                         if len(failures) > 1 else ""), file=sys.stderr)
        return 2
    return 0 if all(r["ok"] for r in all_results) else 1


#: log mismatches printed on the console (the reports list every one)
_MAX_ISSUES = 12


def _print_file(res: dict, out_dir: Path, progress) -> None:
    from ..requirements.expect import label
    head = {"pass": "PASS", "fail": "FAIL", "xfail": "XFAIL", "xpass": "XPASS"}[res["verdict"]]
    lines = [f"{head} {res['file']}: {res['title']}"]
    if res.get("expected_failure"):
        lines.append(f"  expected to fail: {res['expected_failure']}")
    for text in res.get("unexpected_passes") or ():
        lines.append(f"  unexpected pass: {text}")
    issues = res.get("metadata_issues") or []
    for issue in issues[:_MAX_ISSUES]:
        lines.append(f"  log mismatch: {issue}")
    if len(issues) > _MAX_ISSUES:   # a vehicle change alters dozens of gains: all in the reports
        lines.append(f"  log mismatch: ... and {len(issues) - _MAX_ISSUES} more (every one in "
                     f"{out_dir}/report.md)")
    for r in res["requirements"]:
        margin = "—" if r["margin"] is None else f"{r['margin']:+.4g} {r['unit']}"
        at = "" if r["worst_time"] is None else f" at t = {r['worst_time']:.3f} s"
        why = f" ({r['expected_failure']})" if r["verdict"] == "xfail" and \
            r["expected_failure"] != res.get("expected_failure") else ""
        lines.append(f"  {label(r['verdict'])} {r['id']}: margin {margin}{at}{why}")
    if res.get("sweep"):
        sw = res["sweep"]
        nf = sum(not p["passed"] for p in sw["points"])
        lines.append(f"  sweep: {len(sw['points']) - nf}/{len(sw['points'])} points pass")
    s = res.get("search")
    if s:
        found = "none" if s["found"] is None else f"{s['found']:.4g} {s['unit']}"
        lines.append(f"  {label(s['verdict'])} search {s['parameter']}: "
                     f"largest pass {found} (required >= {s['minimum']:g} {s['unit']})")
    c = res.get("campaign")
    if c:
        pp = c["pass_probability"]
        word = "expected failure" if c.get("classification") == "xfail" else \
            c["verdict"].upper() if c["verdict"] != "pass" else "pass"
        lines.append(f"  {word} campaign: "
                     f"{c['passed']}/{c['samples']} samples pass"
                     + ("" if c["complete"] else f" (of {c['requested']} requested)")
                     + (f", pass probability {pp['estimate']:.3f}" if pp["estimate"] is not None
                        else "") +
                     f" [{pp['low']:.3f}, {pp['high']:.3f}] at {pp['confidence']:g} confidence, "
                     f"required >= {c['required']:g}")
        for r in c["requirements"]:
            s0 = r["sensitivity"][0] if r["sensitivity"] else None
            if s0 and s0["rank_correlation"] != 0:
                lines.append(f"  most sensitive for {r['id']}: {s0['parameter']} "
                             f"(rank correlation with the margin {s0['rank_correlation']:+.2f})")
    if not res.get("complete", True):
        lines.append("  INCOMPLETE: interrupted; the reports hold the runs that finished")
    lines.append(f"  reports: {out_dir}/index.html, report.md, junit.xml, results.json")
    text = "\n".join(lines)
    if progress.bar is not None:
        progress.bar.clear()
    print(text, flush=True)
