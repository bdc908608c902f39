/* What every toy FMU of tests/fmus/ writes the same way, in one place: the FMI 2.0 functions
 * they do not support (FMU state, derivatives, asynchronous steps, reset), the ones with
 * nothing to do (platform, version, debug logging, terminate, free), and one-line macros for
 * the getters and setters of a type they have no variables of (an empty call is fine, any
 * value reference an error) and for the status getters with nothing to report.
 *
 * Against fmi2Functions.h only, like the toy FMUs themselves; included by exactly one C file
 * of each toy FMU (it defines functions). */
#ifndef TOY_FMU_H
#define TOY_FMU_H

#include <stdlib.h>

#include "fmi2Functions.h"

#define TOY_NO_GET(NAME, T)                                                                \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t n, T v[])       \
    { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
#define TOY_NO_SET(NAME, T) TOY_NO_GET(NAME, const T)
#define TOY_NO_STATUS(NAME, T)                                                             \
    fmi2Status NAME(fmi2Component c, const fmi2StatusKind s, T *v)                         \
    { (void)c; (void)s; (void)v; return fmi2Discard; }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean l, size_t n, const fmi2String x[])
{ (void)c; (void)l; (void)n; (void)x; return fmi2OK; }
void fmi2FreeInstance(fmi2Component c) { free(c); }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }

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

#endif
