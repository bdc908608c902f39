"""Benchmark of the co-simulation master on the paper's sine scenario (not a test).

    python benchmarks/bench_master.py [--duration 30] [--ssp FILE.ssp] [--repeat 1]

Runs the closed loop (LQG + sensors, 0.5 m / 15 s sine, 1 ms) for ``--duration`` seconds of
simulated time and prints, each measured in a fresh subprocess so peak memory is per run:

* our master, Jacobi and Gauss-Seidel, with and without the MCAP log: wall time, steps/s,
  share of the wall time spent inside FMU calls (a separate profiled run), peak RSS;
* ecos (``ecos simulate`` on the exported .ssp, CSV on, as the issue's command) and
  ``fmpy.ssp.simulate_ssp`` on the same .ssp;
* the ratio of our logged run to ecos (the goal: <= 1.0);
* peak RSS of ``verify simulate`` (log on, nothing kept in memory) for ``--duration`` and
  ten times as long: memory must not grow with the run length.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SCENARIO = """scenario:
  duration: {duration} s
  step: 1 ms
  seed: 1
  setpoint: {{kind: sine, amplitude: 0.5 m, period: 15 s}}
"""


def _peak_mib(children: bool = False) -> float:
    """Peak resident memory of this process (VmHWM: unlike ru_maxrss it is not inherited
    across exec from the parent), or of the waited-for children (ecos)."""
    if children:
        return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def one(config: dict) -> dict:
    """Run one configuration in this process and return its measurements."""
    from verifier.scenario import scenario_from_text

    kind = config["kind"]
    duration = config["duration"]
    ssp = config["ssp"]
    steps = round(duration / 1e-3)
    out: dict = {"steps": steps}
    if kind == "master":
        from verifier.master import simulate
        scen = scenario_from_text(SCENARIO.format(duration=duration))
        log = config.get("log")
        t = time.perf_counter()
        r = simulate(scen, ssp=ssp, log=log, scheme=config["scheme"],
                     profile=config.get("profile", False), record=config.get("record", True))
        out["wall"] = time.perf_counter() - t
        out["status"] = r.status
        if r.fmu_time is not None:
            out["fmu_time"] = r.fmu_time
        if log:
            out["log_bytes"] = Path(log).stat().st_size
    elif kind == "cli":
        from verifier.cli import main as cli_main
        scen = Path(config["work"]) / f"scenario-{duration:g}.yaml"
        scen.write_text(SCENARIO.format(duration=duration))
        log = Path(config["work"]) / f"cli-{duration:g}.mcap"
        t = time.perf_counter()
        code = cli_main(["simulate", str(scen), "--ssp", ssp, "--log", str(log)])
        out["wall"] = time.perf_counter() - t
        out["status"] = "completed" if code == 0 else f"exit {code}"
        out["log_bytes"] = log.stat().st_size
    elif kind == "ecos":
        t = time.perf_counter()
        cp = subprocess.run([config["ecos"], "simulate", "--path", ssp, "--stepSize", "0.001",
                             "--stopTime", str(duration), "-l", "warn"], cwd=config["cwd"],
                            capture_output=True, text=True)
        out["wall"] = time.perf_counter() - t
        out["status"] = "completed" if cp.returncode == 0 else f"failed: {cp.stderr[-200:]}"
    elif kind == "fmpy":
        from fmpy.ssp.simulation import simulate_ssp
        t = time.perf_counter()
        simulate_ssp(ssp, stop_time=duration, step_size=1e-3)
        out["wall"] = time.perf_counter() - t
        out["status"] = "completed"
    out["peak_mib"] = _peak_mib(children=kind == "ecos")
    return out


def _sub(config: dict) -> dict:
    cp = subprocess.run([sys.executable, __file__, "--one", json.dumps(config)],
                        capture_output=True, text=True)
    if cp.returncode != 0:
        return {"wall": float("nan"), "status": f"failed: {cp.stderr.strip()[-300:]}",
                "peak_mib": float("nan"), "steps": 0}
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


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds")
    ap.add_argument("--ssp", help="closed-loop SSP (default: build the FMUs into a temp dir)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per configuration (best kept)")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(json.loads(args.one))))
        return 0

    from verifier.master import default_ssp, export_scenario_ssp
    from verifier.scenario import scenario_from_text

    work = Path(tempfile.mkdtemp(prefix="bench-master-"))
    base = Path(args.ssp) if args.ssp else default_ssp(build_dir=work / "fmus")
    scen = scenario_from_text(SCENARIO.format(duration=args.duration))
    ssp = str(export_scenario_ssp(scen, work / "BalancingRobot.ssp", ssp=base))
    common = {"duration": args.duration, "ssp": ssp}

    rows = []
    for scheme in ("jacobi", "gauss-seidel"):
        for logged in (True, False):
            cfg = dict(common, kind="master", scheme=scheme,
                       log=str(work / f"{scheme}.mcap") if logged else None)
            res = min((_sub(cfg) for _ in range(args.repeat)), key=lambda r: r["wall"])
            prof = _sub(dict(cfg, profile=True))
            res["fmu_share"] = prof.get("fmu_time", float("nan")) / prof["wall"]
            rows.append((f"master {scheme}, {'log' if logged else 'no log'}", res))
    exe = _ecos_binary(work)
    if exe:
        res = min((_sub(dict(common, kind="ecos", ecos=exe, cwd=str(work)))
                   for _ in range(args.repeat)), key=lambda r: r["wall"])
        rows.append(("ecos simulate (CSV on)", res))
    else:
        rows.append(("ecos simulate", {"status": "not installed (pip install ecospy)",
                                       "wall": float("nan"), "peak_mib": float("nan"),
                                       "steps": 0}))
    rows.append(("fmpy.ssp.simulate_ssp", _sub(dict(common, kind="fmpy"))))

    print(f"sine scenario, {args.duration:g} s at 1 ms ({round(args.duration / 1e-3)} steps), "
          f"4 FMUs, {ssp}")
    print(f"{'run':34s} {'wall s':>8s} {'steps/s':>9s} {'in FMUs':>8s} {'peak MiB':>9s}  status")
    for name, r in rows:
        sps = r["steps"] / r["wall"] if r.get("wall") and r["wall"] == r["wall"] else float("nan")
        share = r.get("fmu_share")
        share_text = f"{100 * share:7.1f}%" if share is not None and share == share else \
            f"{'-':>8s}"
        print(f"{name:34s} {r['wall']:8.3f} {sps:9.0f} {share_text} {r['peak_mib']:9.1f}  "
              f"{r['status']}")
    print()
    print("verify simulate (log streamed, record=False): peak memory against run length")
    for factor in (1, 10):
        dur = args.duration * factor
        r = _sub(dict(common, kind="cli", duration=dur, work=str(work)))
        print(f"  {dur:7g} s simulated: wall {r['wall']:8.3f} s, peak RSS {r['peak_mib']:7.1f} "
              f"MiB, log {r.get('log_bytes', 0) / 2 ** 20:6.1f} MiB  {r['status']}")
    logged = [r for n, r in rows if n.startswith("master") and n.endswith(", log")]
    ecos = [r for n, r in rows if n.startswith("ecos") and r["wall"] == r["wall"]]
    if ecos:
        best = min(r["wall"] for r in logged)
        worst = max(r["wall"] for r in logged)
        print(f"ratio master (logging on) / ecos: {best / ecos[0]['wall']:.2f} .. "
              f"{worst / ecos[0]['wall']:.2f} (goal <= 1.0)")
    shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
