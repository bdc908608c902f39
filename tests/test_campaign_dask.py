"""Campaigns on dask.distributed, on the real closed loop: a scheduler and two worker
processes started here on localhost give the same results.json as the embedded
LocalCluster and as --jobs 1; a worker that dies costs only its batch; Ctrl-C leaves a valid
report marked incomplete."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import dask
import pytest

from dask_cluster import external_cluster
from verifier.cli import main
from verifier.executor import Executor

ROOT = Path(__file__).resolve().parents[1]

CAMPAIGN = """\
id: short_campaign
title: Short push campaign
source: test
scenario:
  duration: 1.5 s
  step: 1 ms
  seed: 1
  setpoint: {kind: constant, value: 0 m}
  push: {time: 0.3 s, force: 2 N, duration: 0.1 s}
campaign:
  samples: 6
  sampler: sobol
  seed: 7
  vary:
    vehicle.chassis.mass: {normal: {std: 5 %}}
    parameters.sensors.gyro_bias: {normal: {mean: 0 deg/s, std: 0.5 deg/s}}
    push.force: {uniform: {low: 0.5 N, high: 4 N}}
  pass_probability: 0.5
  confidence: 0.9
requirements:
  - id: upright
    text: The vehicle does not fall.
    no_event: {signal: plant.fallen}
  - id: wheel-speed
    text: The gearbox output stays below 110 rpm.
    always: {signal: plant.gearbox_speed_rpm, abs: true, below: 110 rpm}
"""


@pytest.mark.slow
def test_external_cluster_localcluster_and_one_job_give_the_same_results(tmp_path, monkeypatch):
    # the reports' wall-clock record fixed by the reproducible-builds convention
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    path = tmp_path / "campaign.yaml"
    path.write_text(CAMPAIGN)
    out = tmp_path / "out"
    results = {}
    # --jobs 1 (in this process) and the embedded LocalCluster of two processes
    for name, args in (("jobs1", ["--jobs", "1"]), ("local", ["--jobs", "2"])):
        assert main([str(path), "--out", str(out), "--keep-logs", "all", *args]) == 0
        results[name] = (out / "results.json").read_bytes()
    # a real scheduler and two worker processes, in another working directory
    with external_cluster(tmp_path / "cluster", workers=2) as address:
        assert main([str(path), "--out", str(out), "--keep-logs", "all",
                     "--scheduler", address]) == 0
        results["external"] = (out / "results.json").read_bytes()
    assert results["jobs1"] == results["local"] == results["external"]
    res = json.loads(results["jobs1"])
    c = res["campaign"]
    assert c["samples"] == c["requested"] == 6 and c["complete"]
    assert len(c["runs"]) == 6 and all(r["log"] for r in c["runs"])
    # the interval is the exact one for the observed count (checked in test_campaign_stats)
    assert c["pass_probability"]["estimate"] == c["passed"] / 6
    # physics, not the code's own numbers: the wheels must turn faster to catch a harder
    # push, so the wheel-speed margin falls with the push force more than with anything else
    ws = next(r for r in c["requirements"] if r["id"] == "wheel-speed")
    top = ws["sensitivity"][0]
    assert top["parameter"] == "push.force" and top["rank_correlation"] < -0.5
    # each sample's varied values are in the run's own log metadata (the scenario text)
    from verifier.log.reader import read_log
    run = c["runs"][3]
    log = read_log(run["log"])
    assert run["values"]["push.force"] in str(log.metadata)


def die_once(arg):
    """Kills its worker process the first time it sees item 3 (a marker file remembers)."""
    item, marker = arg
    if item == 3 and not os.path.exists(marker):
        Path(marker).write_text("died")
        os._exit(1)
    return item * item


@pytest.mark.slow
def test_a_dead_worker_costs_only_its_batch_which_is_retried(tmp_path):
    marker = str(tmp_path / "died")
    items = [(i, marker) for i in range(8)]
    with Executor(jobs=2) as ex:
        done = ex.map(die_once, items, batch_size=2)
        # the respawned worker too runs without Dask's stack-sampling profiler (it cost
        # about 15 % of a sample's CPU): the nanny hands it the embedded cluster's settings
        ex.client().wait_for_workers(2, timeout=120)
        settings = ex.client().run(lambda: (dask.config.get("distributed.worker.profile.enabled"),
                                            dask.config.get("distributed.admin.tick.interval")))
    assert Path(marker).exists()            # a worker really died
    assert done.complete and done.results == [i * i for i in range(8)]
    assert len(settings) == 2 and set(settings.values()) == {(False, "500ms")}


@pytest.mark.parametrize("jobs", ["1", "2"])
@pytest.mark.slow
def test_ctrl_c_writes_a_valid_report_marked_incomplete(tmp_path, jobs):
    """Ctrl-C at a terminal: SIGINT to the whole process group (the workers of the
    LocalCluster too), after a few samples finished."""
    path = tmp_path / "campaign.yaml"
    # enough samples that the run cannot end before the interrupt arrives: progress comes
    # per batch (about two per worker, at most 8 samples), and the samples got fast (seen:
    # done at 60)
    n = 600
    path.write_text(CAMPAIGN.replace("samples: 6", f"samples: {n}"))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "verifier.cli", str(path), "--out", str(out),
                             "--jobs", jobs], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            # progress lines arrive as printed, so the interrupt comes early
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    seen = []
    deadline = time.monotonic() + 300
    for line in proc.stdout:
        seen.append(line)
        m = re.search(rf"\[(\d+)/{n}\]", line)
        if m and int(m.group(1)) >= 2:
            break
        assert time.monotonic() < deadline, "".join(seen)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout + stderr
    assert "interrupted" in stderr and "Traceback" not in stderr, stderr
    res = json.loads((out / "results.json").read_text())
    c = res["campaign"]
    assert res["complete"] is False and res["passed"] is False
    assert c["verdict"] == "incomplete" and 2 <= c["samples"] < n and c["requested"] == n
    finished = [r for r in c["runs"] if r is not None]
    assert len(finished) == c["samples"]
    assert "incomplete" in (out / "report.md").read_text().lower()
    for r in finished:   # every finished run's kept log is readable
        if r["log"]:
            assert Path(r["log"]).is_file()
