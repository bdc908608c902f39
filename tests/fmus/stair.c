/* Stair: a minimal FMI 2.0 co-simulation FMU that ends the simulation itself, the way the
 * Modelica Reference FMU of the same name does.
 *
 * Integer output `counter` starts at 1 and is incremented at every whole second; Real output
 * `level` = 0.1 m * counter. When the counter reaches `last` (parameter, default 10, i.e. at
 * t = 9 s), fmi2DoStep completes the step to the event, returns fmi2Discard and from then on
 * fmi2GetBooleanStatus(fmi2Terminated) is true and fmi2LastSuccessfulTime is the time reached.
 * Written against fmi2Functions.h only (no project code), so it stands for a foreign FMU.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "toy_fmu.h"

enum { VR_COUNTER = 0, VR_LAST = 1, VR_LEVEL = 2 };

typedef struct {
    int counter, last, terminated, mode;  /* mode: 0 instantiated, 1 init, 2 step, 3 stepFailed */
    double time, next_event;
    fmi2CallbackFunctions cb;
    char name[64];
} Stair;

static void say(Stair *m, fmi2Status st, const char *cat, const char *text)
{
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, st, cat, text);
}


fmi2Component fmi2Instantiate(fmi2String name, fmi2Type t, fmi2String guid, fmi2String loc,
                              const fmi2CallbackFunctions *f, fmi2Boolean v, fmi2Boolean l)
{
    Stair *m = calloc(1, sizeof(Stair));
    (void)t; (void)guid; (void)loc; (void)v; (void)l;
    m->cb = *f;
    strncpy(m->name, name, sizeof m->name - 1);
    m->counter = 1;
    m->last = 10;
    return m;
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0,
                               fmi2Boolean sd, fmi2Real t1)
{
    Stair *m = c;
    (void)td; (void)tol; (void)sd; (void)t1;
    m->time = t0;
    m->next_event = floor(t0) + 1.0;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { ((Stair *)c)->mode = 1; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { ((Stair *)c)->mode = 2; return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Stair *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LEVEL) return fmi2Error;
        v[i] = 0.1 * m->counter;
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer v[])
{
    Stair *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_COUNTER) v[i] = m->counter;
        else if (vr[i] == VR_LAST) v[i] = m->last;
        else return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer v[])
{
    Stair *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LAST || m->mode > 1) return fmi2Error;
        m->last = v[i];
    }
    return fmi2OK;
}
TOY_NO_GET(fmi2GetBoolean, fmi2Boolean)
TOY_NO_GET(fmi2GetString, fmi2String)
TOY_NO_SET(fmi2SetReal, fmi2Real)
TOY_NO_SET(fmi2SetBoolean, fmi2Boolean)
TOY_NO_SET(fmi2SetString, fmi2String)

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean nos)
{
    Stair *m = c;
    const double end = t + h, eps = 1e-9 * (1.0 + fabs(end));
    (void)nos;
    if (m->mode != 2) return fmi2Error;
    while (m->next_event <= end + eps) {
        m->counter++;
        m->next_event += 1.0;
        if (m->counter >= m->last) {
            /* the step is complete up to the event (which is at its end here) */
            m->time = end;
            m->terminated = 1;
            m->mode = 3;
            say(m, fmi2Discard, "logStatusDiscard", "the counter reached its last value");
            return fmi2Discard;
        }
    }
    m->time = end;
    return fmi2OK;
}

TOY_NO_STATUS(fmi2GetStatus, fmi2Status)
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v)
{
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Stair *)c)->time;
    return fmi2OK;
}
TOY_NO_STATUS(fmi2GetIntegerStatus, fmi2Integer)
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v)
{
    if (s != fmi2Terminated) return fmi2Discard;
    *v = ((Stair *)c)->terminated ? fmi2True : fmi2False;
    return fmi2OK;
}
TOY_NO_STATUS(fmi2GetStringStatus, fmi2String)

