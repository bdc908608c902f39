/* Two-state FMI 2.0 co-simulation FMUs, minimal C against fmi2Functions.h only, standing for
 * FMUs of other tools (the features of the Modelica Reference FMUs BouncingBall and
 * VanDerPol):
 *
 *  -DMODEL_BALL: h (m, through the SimpleType Position), v (m/s, through Velocity); parameters
 *      g (m/s2, Acceleration) and e (coefficient of restitution, dimensionless);
 *      der(h) = v, der(v) = g; at h <= 0 moving down: h = 0, v = -e v.
 *  -DMODEL_VDP: x0, x1 (dimensionless, no unit); parameter mu;
 *      der(x0) = x1, der(x1) = mu (1 - x0^2) x1 - x0. The outputs' start values have
 *      initial="exact" and may be set before initialization (FMI 2.0 table 4.2.4).
 *
 * Variables: value references 0, 1 the states (outputs), 2, 3 the parameters, 4, 5 their
 * derivatives (locals). doStep integrates with explicit Euler substeps of 1e-4 s (any fixed
 * scheme will do: the tests compare the master with FMPy on this same binary).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

typedef struct {
    double r[6];
    double time;
    int mode; /* 0 instantiated, 1 init, 2 step */
    fmi2CallbackFunctions cb;
} Inst;

static void derivatives(Inst *m)
{
#ifdef MODEL_BALL
    m->r[4] = m->r[1];
    m->r[5] = m->r[2];
#else
    m->r[4] = m->r[1];
    m->r[5] = m->r[2] * (1.0 - m->r[0] * m->r[0]) * m->r[1] - m->r[0];
#endif
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean l, size_t n, const fmi2String x[])
{ (void)c; (void)l; (void)n; (void)x; return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type t, fmi2String guid, fmi2String loc,
                              const fmi2CallbackFunctions *f, fmi2Boolean v, fmi2Boolean l)
{
    Inst *m = calloc(1, sizeof(Inst));
    (void)name; (void)t; (void)guid; (void)loc; (void)v; (void)l;
    m->cb = *f;
#ifdef MODEL_BALL
    m->r[0] = 1.0; m->r[1] = 0.0; m->r[2] = -9.81; m->r[3] = 0.7;
#else
    m->r[0] = 2.0; m->r[1] = 0.0; m->r[2] = 1.0; m->r[3] = 0.0;
#endif
    derivatives(m);
    return m;
}
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1)
{ (void)td; (void)tol; (void)sd; (void)t1; ((Inst *)c)->time = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { ((Inst *)c)->mode = 1; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{ derivatives(c); ((Inst *)c)->mode = 2; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Inst *m = c;
    derivatives(m);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] > 5) return fmi2Error;
        v[i] = m->r[vr[i]];
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Inst *m = c;
    for (size_t i = 0; i < n; i++) {
        /* states (exact start values) and parameters only before initialization ends */
        if (vr[i] > 3 || m->mode == 2) return fmi2Error;
        m->r[vr[i]] = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean nos)
{
    Inst *m = c;
    const double end = t + h, dt0 = 1e-4;
    double now = t;
    (void)nos;
    if (m->mode != 2) return fmi2Error;
    while (now < end - 1e-12) {
        const double dt = fmin(dt0, end - now);
        derivatives(m);
        m->r[0] += dt * m->r[4];
        m->r[1] += dt * m->r[5];
#ifdef MODEL_BALL
        if (m->r[0] <= 0.0 && m->r[1] < 0.0) {
            m->r[0] = 0.0;
            m->r[1] = -m->r[3] * m->r[1];
        }
#endif
        now += dt;
    }
    m->time = end;
    derivatives(m);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v)
{ (void)c; (void)s; (void)v; return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v)
{ (void)c; (void)s; (void)v; return fmi2Discard; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v)
{ (void)c; (void)s; (void)v; return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v)
{ (void)c; (void)s; (void)v; return fmi2Discard; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v)
{ (void)c; (void)s; (void)v; return fmi2Discard; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{ (void)c; (void)s; (void)n; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{ (void)c; (void)s; (void)b; (void)n; return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{ (void)c; (void)b; (void)n; (void)s; return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na,
                                        const fmi2ValueReference b[], size_t nb,
                                        const fmi2Real dv[], fmi2Real v[])
{ (void)c; (void)a; (void)na; (void)b; (void)nb; (void)dv; (void)v; return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer o[], const fmi2Real v[])
{ (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer o[], fmi2Real v[])
{ (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
