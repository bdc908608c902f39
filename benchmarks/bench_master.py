"""Benchmark of the co-simulation master against its limit and against ecos (not a test).

    python benchmarks/bench_master.py [--duration 30] [--repeat 5] [--baseline DIR|REV]

On the sine scenario (0.5 m / 15 s, 1 ms, 4 FMUs) exported once as a stand-alone SSP
(``verify simulate --export-ssp``), measured side by side in one run, every process pinned to
one core (ecos' worker threads would otherwise spin on the second), CPU time (user + system,
of the process or of the child process), the median of ``--repeat`` runs of each
configuration taken in alternating rounds (round 1 runs every configuration once, then
round 2...), so a change in machine load hits every configuration alike:

* the C harness (``benchmarks/harness.c``): the FMU calls of the master's loop in the same
  order, nothing else - the limit; its final outputs are checked against the master's;
* ``ecos simulate --noParallel --noCsv``, and with ``--csvConfig`` naming the signals our log
  records, whole process;
* ``verify simulate --no-log`` and ``--log``, whole process;
* ``simulate()`` in-process: the stepping loop (``RunResult.loop_cpu``), without and with
  the MCAP log, with the compiled kernel and with the Python reference loop;
* ``verify requirements/`` (``--jobs 1``) against a baseline version: this version and the
  baseline both verify the baseline's own requirement files, so both sides do the same work.
  ``--baseline`` is a checkout folder or a git revision, by default :data:`BASELINE` (issue
  8's "today", the last commit of 2026-12-15), taken from this repository's history with
  ``git archive`` into the work folder (a fresh clone has it; without git or history the
  rows say so and are skipped). The baseline runs from its own sources (``PYTHONPATH``,
  checked) with this environment's packages and builds its own FMUs into its own cache
  folder (keyed by its sources) in an untimed warm-up run of its smallest file; both
  sides get a warm-up.
  These two rows alternate in their own ``--req-repeat`` rounds (default 3: a baseline
  round takes about a minute), after the simulation rows;

The package's byte code is compiled first (as installing it does), for this version and the
baseline alike.

then the issue's targets next to the measured ratios, the CPU and compression ratio of the
log's chunk compression against the others on the log's own records (``log_compression.py``),
and the peak memory of ``verify simulate --log`` for ``--duration`` and ten times as long (it
must not grow).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
HERE = Path(__file__).resolve().parent
#: issue 8's "today" (2026-12-15): the version verify requirements/ is compared against
BASELINE = "027de96"
sys.path.insert(0, str(ROOT))

SCENARIO = """scenario:
  duration: {duration} s
  step: 1 ms
  seed: 1
  setpoint: {{kind: sine, amplitude: 0.5 m, period: 15 s}}
"""


def _cpu_children() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _one_core() -> None:
    """Runs in each child before it starts: the child and its threads on one core. ecos
    starts worker threads even with ``--noParallel``; on an idle second core they spin, and
    its CPU time (0.65 s on one run) then counts work no one asked for, so a ratio to it
    would flatter the tool; on one core ecos is at its best (0.32 s), and so is everyone."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})


def _child(cmd: list[str], cwd: Path, env=None) -> tuple[float, subprocess.CompletedProcess]:
    """CPU seconds of the child process running ``cmd`` (user + system), on one core."""
    c0 = _cpu_children()
    cp = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env,
                        preexec_fn=_one_core)
    return _cpu_children() - c0, cp


def _peak_mib() -> float:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one(config: dict) -> dict:
    """One in-process configuration, in a fresh process (``--one``)."""
    from verifier.master import simulate

    kind = config["kind"]
    if kind == "inprocess":
        r = simulate(config["scenario"], ssp=config["ssp"], log=config.get("log"),
                     record=False, kernel=config["kernel"])
        out = {"cpu": r.loop_cpu, "steps": r.steps, "status": r.status}
        if config.get("log"):
            out["log_bytes"] = Path(config["log"]).stat().st_size
        return out
    if kind == "plan":
        return dump_plan(config)
    if kind == "cli":
        from verifier.cli import main as cli_main
        code = cli_main(["simulate", config["scenario"], "--ssp", config["ssp"], "--log",
                         config["log"]])
        return {"status": "completed" if code == 0 else f"exit {code}",
                "peak_mib": _peak_mib(), "log_bytes": Path(config["log"]).stat().st_size}
    raise ValueError(kind)


def dump_plan(config: dict) -> dict:
    """Run the scenario with an observer that writes the master's plan for the C harness,
    and return the run's final Real outputs (to compare with the harness')."""
    from verifier.master import simulate
    from verifier.master.observers import Observer
    from verifier.master.plan import TYPES

    work = Path(config["work"])

    class Dump(Observer):
        def started(self, run):
            lines = []
            stop = run.stop_flag
            pos = {p.name: i for i, p in enumerate(run.plans)}
            stop_c = pos[stop[2]] if stop else -1
            stop_i = stop[1] if stop else -1
            lines.append(f"{run.t0!r} {run.h!r} {run.n} {stop_c} {stop_i} {len(run.plans)}")
            for p in run.plans:
                inst = p.inst
                lib_dir = work / "fmu" / p.name
                if lib_dir.exists():
                    shutil.rmtree(lib_dir)
                shutil.copytree(inst.unzip_dir, lib_dir)
                lib = lib_dir / "binaries" / "linux64" / f"{inst.cs.modelIdentifier}.so"
                uri = (lib_dir / "resources").as_uri()
                lines.append(f"{lib} {p.name} {inst.md.guid} {uri}")
                for t in TYPES:
                    b = p.buffers[t]
                    lines.append(f"{b.n_out} {b.n_in} "
                                 + " ".join(str(v.valueReference) for v in b.outputs) + " "
                                 + " ".join(str(v.valueReference) for v in b.inputs))
                vals = run.values[p.name]
                lines.append(str(len(vals)))
                for var, value in vals.items():
                    v = inst.variables[var]
                    ty = TYPES.index(v.type)
                    lines.append(f"{ty} {v.valueReference} "
                                 f"{float(int(value)) if ty else value!r}")
            order = {name: i for i, name in enumerate(run.order)}
            routes = []
            index = {}
            for c, sv, dv, f, o in run.connections:
                src, dst = run.by_name[c.start_element], run.by_name[c.end_element]
                sb, db = src.buffers[sv.type], dst.buffers[dv.type]
                at_start = (run.scheme == "jacobi" or order[src.name] >= order[dst.name]
                            or (run.cut is not None and (src.name, dst.name) in run.cut))
                tf = int(f != 1.0 or o != 0.0)
                index[c.end] = len(routes)
                routes.append(f"{int(at_start)} {TYPES.index(sv.type)} {pos[dst.name]} "
                              f"{db.n_out + db.index_in(dv.name)} {pos[src.name]} "
                              f"{sb.index_out(sv.name)} {tf} {f!r} {o!r}")
            lines.append(str(len(routes)))
            lines += routes
            steps = []
            for key in run.init_order:
                comp, _, var = key.partition(".")
                p = run.by_name[comp]
                v = p.inst.variables[var]
                b = p.buffers[v.type]
                ty = TYPES.index(v.type)
                if v.causality == "output":
                    steps.append(f"0 {pos[comp]} {ty} {v.valueReference} {b.index_out(var)}")
                else:
                    steps.append(f"1 {index[key]} {ty} {v.valueReference} "
                                 f"{b.n_out + b.index_in(var)}")
            lines.append(str(len(steps)))
            lines += steps
            (work / "plan.txt").write_text("\n".join(lines) + "\n")
            self.reals = [f"{p.name}.{v.name}" for p in run.plans for v in p.real.outputs]

    dump = Dump()
    r = simulate(config["scenario"], ssp=config["ssp"], record=True, observers=[dump])
    return {"final": [float(r[name].values[-1]) for name in dump.reals], "steps": r.steps}


def _sub(config: dict) -> dict:
    cp = subprocess.run([sys.executable, __file__, "--one", json.dumps(config)],
                        capture_output=True, text=True, preexec_fn=_one_core)
    if cp.returncode != 0:
        return {"cpu": float("nan"), "status": f"failed: {cp.stderr.strip()[-300:]}"}
    return json.loads(cp.stdout.strip().splitlines()[-1])


def _ecos_binary(work: Path) -> str | None:
    """ecos' command line; the ecospy wheel ships it without the executable bit, so an
    executable copy is made in ``work``."""
    exe = shutil.which("ecos")
    if exe:
        return exe
    try:
        import ecospy
    except ImportError:
        return None
    path = Path(ecospy.__file__).parent / "binaries" / "ecos"
    if not path.exists():
        return None
    copy = work / "ecos"
    shutil.copyfile(path, copy)
    copy.chmod(0o755)
    return str(copy)


def _csv_config(path: Path, signals: list[str]) -> Path:
    by: dict[str, list[str]] = {}
    for s in signals:
        comp, _, var = s.partition(".")
        by.setdefault(comp, []).append(var)
    parts = ['<ecos:LogConfig xmlns:ecos="http://github.com/Ecos-platform/ecos">',
             "  <ecos:components>"]
    for comp, names in by.items():
        parts.append(f'    <ecos:component name="{comp}">')
        parts += [f'      <ecos:variable name="{n}"/>' for n in names]
        parts.append("    </ecos:component>")
    parts += ["  </ecos:components>", "</ecos:LogConfig>"]
    path.write_text("\n".join(parts) + "\n")
    return path


def _byte_compile(root: Path) -> None:
    """Write the byte code of ``root``'s ``verifier`` package, as installing a package does.
    An editable install under ``PYTHONDONTWRITEBYTECODE=1`` (set on the project's machines)
    never writes it, and each start would then compile the tool's modules from source
    (about 0.1 s of CPU): that is not the tool's cost, and ecos is measured compiled too."""
    import compileall
    compileall.compile_dir(str(root / "verifier"), quiet=1)


def _harness(work: Path) -> Path:
    from verifier.fmubuild.compiler import find_compiler
    exe = work / "harness"
    cmd = [*find_compiler(), "-O2", "-std=c99", "-o", str(exe), str(HERE / "harness.c"), "-ldl"]
    subprocess.run(cmd, check=True, capture_output=True)
    return exe


def baseline_checkout(spec: str, work: Path) -> tuple[Path | None, str]:
    """The baseline's source folder: ``spec`` itself when it is a folder, else the git
    revision ``spec`` of this repository extracted with ``git archive`` into ``work``;
    ``(None, why)`` when that cannot be done."""
    if Path(spec).is_dir():
        return Path(spec).resolve(), ""
    import io
    import tarfile
    try:
        cp = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", spec],
                            capture_output=True)
    except OSError as exc:
        return None, f"no git ({exc.strerror})"
    if cp.returncode != 0:
        return None, f"git archive {spec}: {cp.stderr.decode(errors='replace').strip()[:160]}"
    dest = work / f"baseline-{spec}"
    with tarfile.open(fileobj=io.BytesIO(cp.stdout)) as tar:
        tar.extractall(dest, filter="data") if hasattr(tarfile, "data_filter") \
            else tar.extractall(dest)
    return dest, ""


def _runs_from(root: Path, env: dict, cwd: Path) -> bool:
    """Whether ``python -m verifier.cli`` started with ``env`` in ``cwd`` imports the package
    under ``root`` (and not another copy, e.g. this version's editable install)."""
    cp = subprocess.run([sys.executable, "-c", "import verifier; print(verifier.__file__)"],
                        cwd=cwd, env=env, capture_output=True, text=True)
    return cp.returncode == 0 and Path(cp.stdout.strip()).resolve().is_relative_to(
        root.resolve())


def requirement_configs(spec: str | None, work: Path) -> list:
    """The ``verify requirements/`` rows: ``(name, key, run)`` of this version and the
    baseline ``spec`` (see the module docstring), both on the baseline's files."""
    base, why = (None, "") if spec in (None, "", "none") else baseline_checkout(spec, work)
    if why:
        print(f"verify requirements/: no baseline ({why}); this version's files alone")
    req = str((base or ROOT) / "requirements")
    sides = [("now", ROOT, os.environ.copy())]
    if base is not None:
        _byte_compile(base)
        sides.append(("baseline", base, dict(os.environ, PYTHONPATH=str(base))))
    out = []
    for side, root, env in sides:
        if not _runs_from(root, env, work):
            print(f"verify requirements/: the {side} side would not run from {root}; skipped")
            continue
        cmd = [sys.executable, "-m", "verifier.cli", req, "--jobs", "1", "--out",
               str(work / f"rep-{side}")]
        # warm-up on the smallest file: builds the side's FMUs into its cache folder
        small = min(Path(req).glob("*.yaml"), key=lambda p: p.stat().st_size)
        _child([*cmd[:3], str(small), "--jobs", "1", "--out", str(work / f"warm-{side}")],
               work, env=env)

        def run(cmd=cmd, env=env):
            cpu, cp = _child(cmd, work, env=env)
            last = (cp.stdout.strip().splitlines() or [""])[-1]
            return cpu, "ok" if cp.returncode in (0, 1) and last.startswith("summary:") \
                else f"exit {cp.returncode}: {(cp.stderr or cp.stdout).strip()[-200:]}"
        label = base.name if Path(spec).is_dir() else spec
        name = (f"verify {'baseline ' if base else ''}requirements/ (--jobs 1)"
                if side == "now" else f"  same, baseline {label}")
        out.append((name, "req" if side == "now" else "req_base", run))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    ap.add_argument("--repeat", type=int, default=5, help="rounds (median kept; >= 5)")
    ap.add_argument("--baseline", default=BASELINE, help="earlier version for the verify "
                    "requirements/ comparison: a checkout folder or a git revision (default "
                    f"{BASELINE}); 'none': this version's requirements/ alone")
    ap.add_argument("--req-repeat", type=int, default=3,
                    help="alternating rounds of the verify requirements/ rows (median kept)")
    ap.add_argument("--no-requirements", action="store_true",
                    help="skip the verify requirements/ rows")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(json.loads(args.one))))
        return 0

    from verifier.log import read_log
    from verifier.master import default_ssp, export_scenario_ssp
    from verifier.scenario import scenario_from_text

    _byte_compile(ROOT)
    work = Path(tempfile.mkdtemp(prefix="bench-master-"))
    steps = round(args.duration / 1e-3)
    scen_path = work / "sine.yaml"
    scen_path.write_text(SCENARIO.format(duration=args.duration))
    scen = scenario_from_text(SCENARIO.format(duration=args.duration))
    ssp = str(export_scenario_ssp(scen, work / "BalancingRobot.ssp",
                                  ssp=default_ssp(build_dir=work / "fmus")))
    py = sys.executable
    verify = [py, "-m", "verifier.cli"]
    log = str(work / "run.mcap")
    ref = _sub({"kind": "inprocess", "scenario": str(scen_path), "ssp": ssp, "log": log,
                "kernel": "c"})
    signals = list(read_log(log).signals)

    plan = _sub({"kind": "plan", "scenario": str(scen_path), "ssp": ssp, "work": str(work)})
    exe = _harness(work)
    ecos = _ecos_binary(work)
    csv_cfg = _csv_config(work / "LogConfig.xml", signals)

    def harness():
        cpu, cp = _child([str(exe), str(work / "plan.txt")], work)
        out = json.loads(cp.stdout)
        agree = out["final"] == plan["final"] and out["steps"] == plan["steps"]
        return out["loop_cpu"], "same final outputs as the master" if agree else \
            "final outputs DIFFER from the master's"

    def proc(cmd):
        def run():
            cpu, cp = _child(cmd, work)
            return cpu, "ok" if cp.returncode == 0 else f"exit {cp.returncode}: " \
                f"{(cp.stderr or cp.stdout).strip()[-200:]}"
        return run

    def inproc(kernel, logged):
        def run():
            r = _sub({"kind": "inprocess", "scenario": str(scen_path), "ssp": ssp,
                      "log": log if logged else None, "kernel": kernel})
            size = f", log {r['log_bytes'] / 2 ** 20:.2f} MiB" if "log_bytes" in r else ""
            return r["cpu"], f"{r['status']}{size}"
        return run

    configs = [
        ("C harness: the master's FMU calls only (limit)", "harness", harness),
        ("ecos simulate --noParallel --noCsv", "ecos", None),
        (f"ecos --noParallel --csvConfig ({len(signals)} signals)", "ecos_csv", None),
        ("verify simulate --no-log", "cli_nolog",
         proc([*verify, "simulate", str(scen_path), "--ssp", ssp, "--no-log"])),
        ("verify simulate --log run.mcap", "cli_log",
         proc([*verify, "simulate", str(scen_path), "--ssp", ssp, "--log", log])),
        ("simulate() in-process, no log: the loop", "loop", inproc("c", False)),
        ("simulate() in-process, MCAP log: the loop", "loop_log", inproc("c", True)),
        ("  same, Python reference loop, no log", "py_loop", inproc("python", False)),
        ("  same, Python reference loop, MCAP log", "py_loop_log", inproc("python", True)),
    ]
    if ecos:
        configs[1] = (configs[1][0], "ecos", proc(
            [ecos, "simulate", "--path", ssp, "--stepSize", "0.001", "--stopTime",
             str(args.duration), "--noParallel", "--noCsv", "-l", "warn"]))
        configs[2] = (configs[2][0], "ecos_csv", proc(
            [ecos, "simulate", "--path", ssp, "--stepSize", "0.001", "--stopTime",
             str(args.duration), "--noParallel", "--csvConfig", str(csv_cfg), "-l", "warn"]))
    else:
        configs = [c for c in configs if not c[1].startswith("ecos")]
    req_configs = [] if args.no_requirements else \
        requirement_configs(args.baseline, work)

    samples: dict[str, list[float]] = {key: [] for _, key, _ in configs}
    status: dict[str, str] = {}
    # every other round runs the configurations in reverse order, so neither side of a ratio
    # always runs right after the other (caches warmed, load changing during a round)
    for i in range(args.repeat):
        for _, key, run in configs[::-1] if i % 2 else configs:
            cpu, st = run()
            samples[key].append(cpu)
            if st not in ("ok", "completed") or key not in status:
                status[key] = st
    for i in range(args.req_repeat if req_configs else 0):   # their own alternating rounds
        for _, key, run in req_configs[::-1] if i % 2 else req_configs:
            cpu, st = run()
            samples.setdefault(key, []).append(cpu)
            if st != "ok" or key not in status:
                status[key] = st
    med = {k: statistics.median(v) for k, v in samples.items()}

    print(f"sine scenario, {args.duration:g} s at 1 ms ({steps} steps), 4 FMUs, exported SSP; "
          f"CPU time, median of {args.repeat} alternating rounds (load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; the tool's byte code compiled)")
    print(f"| run | CPU s | per 1 ms step | status |\n|---|---|---|---|")
    for name, key, _ in configs + req_configs:
        per = f"{1e6 * med[key] / steps:.1f} us" if not key.startswith("req") else "-"
        print(f"| {name} | {med[key]:.3f} | {per} | {status[key]} |")
    print()

    def ratio(a, b):
        return med[a] / med[b] if a in med and b in med and med[b] else float("nan")
    targets = [
        ("verify simulate --no-log / ecos --noCsv", ratio("cli_nolog", "ecos"), "<= 1.0"),
        ("verify simulate --log / ecos with CSV", ratio("cli_log", "ecos_csv"), "<= 0.5"),
        ("verify simulate --log / --no-log", ratio("cli_log", "cli_nolog"), "<= 1.5"),
        ("in-process loop, no log / C harness", ratio("loop", "harness"), "<= 1.5"),
        ("in-process loop with MCAP log, per step [us]",
         1e6 * med["loop_log"] / steps, "<= 5"),
    ]
    if "req_base" in med:
        targets.append(("verify requirements/: baseline / now", ratio("req_base", "req"),
                        ">= 5"))
    print("| target | measured | goal |\n|---|---|---|")
    for name, value, goal in targets:
        print(f"| {name} | {value:.2f} | {goal} |")
    print()
    from log_compression import compression_table   # benchmarks/, beside this file
    compression_table(log, steps, args.repeat)
    print("verify simulate --log: peak memory against run length")
    for factor in (1, 10):
        dur = args.duration * factor
        path = work / f"long-{factor}.yaml"
        path.write_text(SCENARIO.format(duration=dur))
        r = _sub({"kind": "cli", "scenario": str(path), "ssp": ssp,
                  "log": str(work / f"long-{factor}.mcap")})
        print(f"  {dur:7g} s simulated: peak RSS {r.get('peak_mib', float('nan')):7.1f} MiB, "
              f"log {r.get('log_bytes', 0) / 2 ** 20:6.2f} MiB  {r.get('status')}")
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
