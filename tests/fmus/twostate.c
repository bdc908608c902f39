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
#include "toy_fmu.h"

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
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1)
{ (void)td; (void)tol; (void)sd; (void)t1; ((Inst *)c)->time = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { ((Inst *)c)->mode = 1; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{ derivatives(c); ((Inst *)c)->mode = 2; return fmi2OK; }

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
TOY_NO_GET(fmi2GetInteger, fmi2Integer)
TOY_NO_GET(fmi2GetBoolean, fmi2Boolean)
TOY_NO_GET(fmi2GetString, fmi2String)
TOY_NO_SET(fmi2SetInteger, fmi2Integer)
TOY_NO_SET(fmi2SetBoolean, fmi2Boolean)
TOY_NO_SET(fmi2SetString, fmi2String)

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

TOY_NO_STATUS(fmi2GetStatus, fmi2Status)
TOY_NO_STATUS(fmi2GetRealStatus, fmi2Real)
TOY_NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
TOY_NO_STATUS(fmi2GetBooleanStatus, fmi2Boolean)
TOY_NO_STATUS(fmi2GetStringStatus, fmi2String)
