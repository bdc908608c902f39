"""An FMU that crashes the process - SIGSEGV, abort (SIGABRT), SIGBUS - inside fmi2DoStep is
reported in one line naming the component, its library and the FMI call, exit code 2, and
the log of what ran is renamed into place and stays readable (its complete chunks)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from test_master_toyfmu import project_fmus
from verifier.log.reader import read_log

CRASH_C = r"""
/* Crash injection: y = u; from t = crash_time on, fmi2DoStep crashes the process:
 * crash_kind 1 writes through a null pointer (SIGSEGV), 2 calls abort(), 3 raises SIGBUS. */
#include <signal.h>
#include <stdlib.h>
#include "fmu_glue.h"

fmi2Status model_init(ModelInstance *m) { (void)m; return fmi2OK; }

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    (void)h;
    if (t >= m->v.crash_time - 1e-9) {
        if (m->v.crash_kind == 1) {
            volatile int *p = (volatile int *)0;
            *p = 1;
        } else if (m->v.crash_kind == 2) {
            abort();
        } else {
            raise(SIGBUS);
        }
    }
    return fmi2OK;
}

void model_outputs(ModelInstance *m) { m->v.y = m->v.u; }
"""


@pytest.fixture(scope="module")
def crash_ssp(tmp_path_factory):
    from verifier.fmubuild import ModelSpec, build_fmu
    from verifier.fmubuild.spec import output, param, real_input
    from verifier.system.closed_loop import CONNECTIONS, structure_from_fmus
    from verifier.system.ssp_write import write_ssp

    out = tmp_path_factory.mktemp("crash")
    spec = ModelSpec(
        model_identifier="Crash", model_name="Crash",
        description="Test component that crashes the process at a given time",
        variables=(
            real_input("u", 0.0, "rad", "Any signal"),
            param("crash_time", 1.5, "s", "fmi2DoStep crashes from this time on"),
            param("crash_kind", 1, None, "1 SIGSEGV, 2 abort, 3 SIGBUS"),
            output("y", "rad", "u, passed through", depends=("u",), initial_depends=("u",)),
        ))
    spec.check()
    model_dir = out / "crash_model"
    model_dir.mkdir()
    (model_dir / "model.c").write_text(CRASH_C)
    fmus = {name.lower(): path for name, path in project_fmus().items()}
    fmus["crash"] = build_fmu(spec, model_dir, out)
    system = structure_from_fmus("CrashingLoop", fmus,
                                 CONNECTIONS + (("plant", "theta", "crash", "u"),))
    return write_ssp(system, out / "CrashingLoop.ssp")


@pytest.mark.parametrize("kind, signal", [(1, "SIGSEGV"), (2, "SIGABRT"), (3, "SIGBUS")])
def test_crash_names_component_and_call_and_keeps_the_log(crash_ssp, tmp_path, kind, signal):
    scen = tmp_path / "s.yaml"
    scen.write_text("scenario:\n  duration: 3 s\n")
    log = tmp_path / "run.mcap"
    cp = subprocess.run([sys.executable, "-m", "verifier.cli", "simulate", str(scen),
                         "--ssp", str(crash_ssp), "--log", str(log), "--set",
                         f"crash.crash_kind={kind}"], capture_output=True, text=True,
                        timeout=300)
    assert cp.returncode == 2, cp.stderr
    lines = cp.stderr.strip().splitlines()
    assert len(lines) == 1, cp.stderr
    assert lines[0].startswith(f"error: component 'crash': its FMU (Crash.so) crashed with "
                               f"{signal}"), lines[0]
    assert " in fmi2DoStep; " in lines[0]
    assert lines[0].endswith(f"the log of what ran is {log}")
    assert not Path(str(log) + ".partial").exists()
    data = read_log(log)
    assert data.truncated and data.status == "incomplete"
    t = data["plant.theta"].t
    assert len(t) > 100 and t[0] == 0.0 and t[-1] < 1.5
