"""Tiny FMI 2.0 co-simulation FMUs compiled for the master's unit tests (no test here).

One C file, three behaviours chosen at compile time:

* ``integrator``: state x, dx/dt = k*u (exact for an input held over the step), y = x;
  declares its state in ModelStructure/Derivatives; y depends on no input.
* ``sampled``: y = k*u with u sampled at the start of each step and held (like our sensors and
  controller); no direct feedthrough, InitialUnknown y depends on u (computed in init mode).
* ``feedthrough``: y = k*u at all times (Outputs and InitialUnknowns depend on u).

Every toy has a parameter ``fail_time``: ``fmi2DoStep`` at t >= fail_time returns
``fmi2Error`` (with a logger message), for the fault-injection tests. Also an Integer output
``steps`` (doStep count), a Boolean output ``positive`` (y > 0) and Integer/Boolean inputs
``iu``/``bu`` copied to ``iy``/``by`` at each step. In step mode an ``fmi2Get`` that follows an
``fmi2Set`` without ``fmi2DoStep`` in between returns ``fmi2Error`` (the FMI 2.0 rule), so a
run that completes shows the master obeys it.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import uuid
import zipfile
from pathlib import Path

FMPY_INCLUDE = Path(__import__("fmpy").__file__).parent / "c-code"

C_SOURCE = r"""
#include <stdlib.h>
#include <string.h>
#include <stdio.h>
#include "fmi2Functions.h"

enum { VR_U, VR_Y, VR_K, VR_X0, VR_FAIL, VR_X, VR_DX, NREAL };
enum { VR_STEPS = NREAL, VR_IU, VR_IY, VR_BU, VR_BY, VR_POS, NVARS };

typedef struct {
    double r[NREAL];
    int steps, iu, iy, bu, by;
    double time;
    int mode;  /* 0 instantiated, 1 init, 2 step, 3 terminated, 4 error */
    int set_since_step;  /* an fmi2Set in step mode not yet followed by fmi2DoStep */
    fmi2CallbackFunctions cb;
    char name[64];
} Inst;

/* FMI 2.0: in step mode no fmi2Get may follow an fmi2Set without an fmi2DoStep between. */
#define STRICT_GET(m) if ((m)->mode == 2 && (m)->set_since_step) { \
    (m)->cb.logger((m)->cb.componentEnvironment, (m)->name, fmi2Error, "logStatusError", \
                   "fmi2Get after fmi2Set without fmi2DoStep"); return fmi2Error; }
#define MARK_SET(m) if ((m)->mode == 2) (m)->set_since_step = 1;

static void upd(Inst *m) {
#if TOY_MODE == 2
    m->r[VR_Y] = m->r[VR_K] * m->r[VR_U];
#elif TOY_MODE == 0
    m->r[VR_Y] = m->r[VR_X];
    m->r[VR_DX] = m->r[VR_K] * m->r[VR_U];
#endif
}

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean l, size_t n, const fmi2String x[]) { return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type t, fmi2String guid, fmi2String loc,
                              const fmi2CallbackFunctions* f, fmi2Boolean v, fmi2Boolean l) {
    Inst *m = calloc(1, sizeof(Inst));
    m->cb = *f;
    strncpy(m->name, name, 63);
    m->r[VR_K] = 1.0; m->r[VR_FAIL] = 1e300;
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1) { ((Inst*)c)->time = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Inst *m = c; m->mode = 1; m->r[VR_X] = m->r[VR_X0]; upd(m);
#if TOY_MODE == 1
    m->r[VR_Y] = m->r[VR_K] * m->r[VR_U];
#endif
    return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Inst *m = c; upd(m);
#if TOY_MODE == 1
    m->r[VR_Y] = m->r[VR_K] * m->r[VR_U];
#endif
    m->mode = 2; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { ((Inst*)c)->mode = 3; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Inst *m = c; STRICT_GET(m) upd(m);
    for (size_t i = 0; i < n; i++) { if (vr[i] >= NREAL) return fmi2Error; v[i] = m->r[vr[i]]; }
    return fmi2OK; }
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Inst *m = c; STRICT_GET(m)
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_STEPS) v[i] = m->steps; else if (vr[i] == VR_IU) v[i] = m->iu;
        else if (vr[i] == VR_IY) v[i] = m->iy; else return fmi2Error; }
    return fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    Inst *m = c; STRICT_GET(m) upd(m);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_BU) v[i] = m->bu; else if (vr[i] == VR_BY) v[i] = m->by;
        else if (vr[i] == VR_POS) v[i] = m->r[VR_Y] > 0; else return fmi2Error; }
    return fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { return fmi2Error; }
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Inst *m = c; MARK_SET(m)
    for (size_t i = 0; i < n; i++) { if (vr[i] >= NREAL) return fmi2Error; m->r[vr[i]] = v[i]; }
    return fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    Inst *m = c; MARK_SET(m)
    for (size_t i = 0; i < n; i++) { if (vr[i] == VR_IU) m->iu = v[i]; else return fmi2Error; }
    return fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    Inst *m = c; MARK_SET(m)
    for (size_t i = 0; i < n; i++) { if (vr[i] == VR_BU) m->bu = v[i]; else return fmi2Error; }
    return fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { return fmi2Error; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) { return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
    const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Integer o[], const fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
    const fmi2Integer o[], fmi2Real v[]) { return fmi2Error; }
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean nos) {
    Inst *m = c;
    if (t >= m->r[VR_FAIL]) {
        m->cb.logger(m->cb.componentEnvironment, m->name, fmi2Error, "logStatusError",
                     "injected fault at t = %g s", t);
        m->mode = 4;
        return fmi2Error;
    }
#if TOY_MODE == 0
    m->r[VR_X] += m->r[VR_K] * m->r[VR_U] * h;
#elif TOY_MODE == 1
    m->r[VR_Y] = m->r[VR_K] * m->r[VR_U];
#endif
    upd(m);
    m->steps += 1; m->iy = m->iu; m->by = m->bu; m->set_since_step = 0;
    m->time = t + h;
    return fmi2OK; }
fmi2Status fmi2CancelStep(fmi2Component c) { return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* v) { return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* v) { return fmi2Error; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* v) { return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* v) { return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* v) { return fmi2Error; }
"""

MODES = {"integrator": 0, "sampled": 1, "feedthrough": 2}


def model_description(name: str, mode: str, guid: str, *, unit: str = "m",
                      drop_dependencies: bool = False, cs_attributes: str = "",
                      fmi_version: str = "2.0", y_init: str | None = None,
                      interface: str = "CoSimulation") -> str:
    y_deps = {"integrator": "", "sampled": "", "feedthrough": "1"}[mode]
    if interface == "CoSimulation":
        cs_attributes = ' canHandleVariableCommunicationStepSize="true"' + cs_attributes
    if y_init is None:
        y_init = {"integrator": "4", "sampled": "1", "feedthrough": "1"}[mode]
    y_dep_attr = "" if drop_dependencies else f' dependencies="{y_deps}"'
    y_init_attr = "" if drop_dependencies else f' dependencies="{y_init}"'
    deriv = ""
    states = ""
    init_states = ""
    if mode == "integrator":
        states = """
  <ScalarVariable name="x" valueReference="5" causality="local" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
  <ScalarVariable name="der(x)" valueReference="6" causality="local" variability="continuous" initial="calculated"><Real derivative="6"/></ScalarVariable>"""
        deriv = '<Derivatives><Unknown index="7" dependencies="1"/></Derivatives>'
        init_states = '<Unknown index="6" dependencies="4"/><Unknown index="7" dependencies="1"/>'
    else:
        states = """
  <ScalarVariable name="x" valueReference="5" causality="local" variability="continuous" initial="calculated"><Real unit="m"/></ScalarVariable>
  <ScalarVariable name="dx" valueReference="6" causality="local" variability="continuous" initial="calculated"><Real/></ScalarVariable>"""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{fmi_version}" modelName="{name}" guid="{guid}" numberOfEventIndicators="0">
 <{interface} modelIdentifier="{name}"{cs_attributes}/>
 <UnitDefinitions>
  <Unit name="1"><BaseUnit/></Unit>
  <Unit name="m"><BaseUnit m="1"/></Unit>
  <Unit name="s"><BaseUnit s="1"/></Unit>
  <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
  <Unit name="cm"><BaseUnit m="1" factor="0.01"/></Unit>
 </UnitDefinitions>
 <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
 <ModelVariables>
  <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real unit="{unit}" start="0"/></ScalarVariable>
  <ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real unit="{unit}"/></ScalarVariable>
  <ScalarVariable name="k" valueReference="2" causality="parameter" variability="fixed" initial="exact"><Real unit="1" start="1"/></ScalarVariable>
  <ScalarVariable name="x0" valueReference="3" causality="parameter" variability="fixed" initial="exact"><Real unit="m" start="0"/></ScalarVariable>
  <ScalarVariable name="fail_time" valueReference="4" causality="parameter" variability="fixed" initial="exact"><Real unit="s" start="1e300"/></ScalarVariable>{states}
  <ScalarVariable name="steps" valueReference="7" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  <ScalarVariable name="iu" valueReference="8" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
  <ScalarVariable name="iy" valueReference="9" causality="output" variability="discrete" initial="calculated"><Integer/></ScalarVariable>
  <ScalarVariable name="bu" valueReference="10" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
  <ScalarVariable name="by" valueReference="11" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
  <ScalarVariable name="positive" valueReference="12" causality="output" variability="discrete" initial="calculated"><Boolean/></ScalarVariable>
 </ModelVariables>
 <ModelStructure>
  <Outputs>
   <Unknown index="2"{y_dep_attr}/>
   <Unknown index="8" dependencies=""/>
   <Unknown index="10" dependencies=""/>
   <Unknown index="12" dependencies=""/>
   <Unknown index="13" dependencies=""/>
  </Outputs>
  {deriv}
  <InitialUnknowns>
   <Unknown index="2"{y_init_attr}/>
   {init_states}
   <Unknown index="8" dependencies=""/>
   <Unknown index="10" dependencies=""/>
   <Unknown index="12" dependencies=""/>
   <Unknown index="13" dependencies=""/>
  </InitialUnknowns>
 </ModelStructure>
</fmiModelDescription>
"""


def build_toy_fmu(out_dir: Path, name: str, mode: str, **md_options) -> Path:
    """Compile a toy FMU ``<out_dir>/<name>.fmu`` (``mode``: integrator, sampled, feedthrough)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        import pytest
        pytest.skip("no C compiler for the toy FMUs")
    out_dir = Path(out_dir)
    work = out_dir / f"_{name}"
    (work / "binaries" / "linux64").mkdir(parents=True, exist_ok=True)
    src = work / "toy.c"
    src.write_text(C_SOURCE)
    so = work / "binaries" / "linux64" / f"{name}.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O2", f"-DTOY_MODE={MODES[mode]}",
                    f"-I{FMPY_INCLUDE}", "-o", str(so), str(src)], check=True)
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"toy/{name}/{mode}")) + "}"
    md = model_description(name, mode, guid, **md_options)
    fmu = out_dir / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        zf.writestr("modelDescription.xml", md)
        zf.write(so, f"binaries/linux64/{name}.so")
    return fmu


def toy_ssp(out_dir: Path, components: dict, connections, parameters=None,
            name: str = "Toys") -> Path:
    """An SSP of toy FMUs: ``components`` maps instance -> mode or (mode, model options);
    ``connections`` are (start element, start connector, end element, end connector)."""
    from verifier.system.closed_loop import add_parameters, structure_from_fmus
    from verifier.system.ssp_write import write_ssp

    out_dir = Path(out_dir)
    fmus = {}
    for inst, spec in components.items():
        mode, options = (spec, {}) if isinstance(spec, str) else spec
        fmus[inst] = build_toy_fmu(out_dir, f"T_{inst}", mode, **options)
    system = structure_from_fmus(name, fmus, connections)
    if parameters:
        add_parameters(system, parameters)
    return write_ssp(system, out_dir / f"{name}.ssp")


_PROJECT: dict = {}


def project_fmus() -> dict:
    """The project's four FMUs, built once per test process into a temporary directory."""
    import tempfile

    if "fmus" not in _PROJECT:
        from verifier.fmubuild import build_fmus
        out = Path(tempfile.mkdtemp(prefix="test-fmus-"))
        _PROJECT["fmus"] = build_fmus(out_dir=out)
        _PROJECT["dir"] = out
    return _PROJECT["fmus"]


def project_ssp() -> Path:
    """The closed loop of :func:`project_fmus` as an SSP (default parameter values)."""
    if "ssp" not in _PROJECT:
        from verifier.master import export_ssp
        fmus = project_fmus()
        _PROJECT["ssp"] = export_ssp(fmus, _PROJECT["dir"] / "BalancingRobot.ssp")
    return _PROJECT["ssp"]


FAULT_C = r"""
/* Fault injection: passes u through to y and fails fmi2DoStep from t = fail_time on. */
#include "fmu_glue.h"

fmi2Status model_init(ModelInstance *m) { (void)m; return fmi2OK; }

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    (void)h;
    if (t >= m->v.fail_time - 1e-9) {
        fmu_log(m, fmi2Error, "injected fault at t = %g s", t);
        return fmi2Error;
    }
    return fmi2OK;
}

void model_outputs(ModelInstance *m) { m->v.y = m->v.u; }
"""


def fault_fmu(out_dir: Path) -> Path:
    """``Fault.fmu`` built with the project's FMU glue and builder: Real input ``u``, output
    ``y = u``, parameter ``fail_time`` [s]; ``fmi2DoStep`` at t >= fail_time logs the reason
    and returns fmi2Error (the glue's own error path, as a real model failure would)."""
    from verifier.fmubuild import ModelSpec, build_fmu
    from verifier.fmubuild.spec import output, param, real_input

    spec = ModelSpec(
        model_identifier="Fault", model_name="Fault",
        description="Test component that fails at a given time",
        variables=(
            real_input("u", 0.0, "rad", "Any signal"),
            param("fail_time", 3.0, "s", "fmi2DoStep fails from this time on"),
            output("y", "rad", "u, passed through", depends=("u",), initial_depends=("u",)),
        ))
    spec.check()
    model_dir = Path(out_dir) / "fault_model"
    model_dir.mkdir(parents=True, exist_ok=True)
    (model_dir / "model.c").write_text(FAULT_C)
    return build_fmu(spec, model_dir, Path(out_dir))


if __name__ == "__main__":  # manual check: python tests/test_master_toyfmu.py DIR
    print(build_toy_fmu(Path(sys.argv[1]), "Toy", "integrator"))
