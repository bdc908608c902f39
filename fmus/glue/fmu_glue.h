/* FMI 2.0 co-simulation glue shared by all FMUs of the project.
 *
 * The glue (fmu_glue.c) implements every fmi2* function: the state machine, argument checks,
 * value access by value reference, FMU state copies and serialisation. A model supplies only
 * its equations through the three hooks below and the generated model_variables.h (from its
 * Python spec), which defines ModelVariables (the FMI variables) and ModelInternal (memory that
 * is not an FMI variable, e.g. integrator states, random generator, sample counters).
 *
 * No global mutable state: everything lives in ModelInstance, so several instances can run in
 * one process.
 */
#ifndef FMU_GLUE_H
#define FMU_GLUE_H

#include <stddef.h>
#include <stdint.h>

#include "fmi2Functions.h"

typedef enum { VT_REAL, VT_INTEGER, VT_BOOLEAN } VarType;
typedef enum { CA_PARAMETER, CA_INPUT, CA_OUTPUT, CA_LOCAL } VarCausality;
typedef enum { VA_FIXED, VA_TUNABLE, VA_DISCRETE, VA_CONTINUOUS } VarVariability;

/* Bounds of a variable (flags of VarInfo.bounds), generated from the spec's min/max: the
 * glue refuses a value outside them at fmi2SetReal/fmi2SetInteger (and in a restored FMU
 * state), so model.c checks only what relates several variables. An exclusive bound is the
 * spec's strict one (value > min); modelDescription.xml carries it as the next
 * representable value, which accepts exactly the same values. */
enum { HAS_MIN = 1, HAS_MAX = 2, MIN_EXCLUSIVE = 4, MAX_EXCLUSIVE = 8 };

typedef struct {
    const char *name;
    VarType type;
    VarCausality causality;
    VarVariability variability;
    size_t offset;  /* of the value inside ModelVariables */
    int bounds;     /* HAS_MIN | HAS_MAX | MIN_EXCLUSIVE | MAX_EXCLUSIVE */
    double min, max;  /* the spec's bounds (exact: Integers fit a double) */
} VarInfo;

#include "model_variables.h"

/* States of the FMI 2.0 co-simulation state machine (bit flags for "allowed in" masks). */
typedef enum {
    ST_INSTANTIATED = 1 << 0,
    ST_INIT_MODE = 1 << 1,
    ST_STEP_COMPLETE = 1 << 2,
    ST_STEP_FAILED = 1 << 3,
    ST_TERMINATED = 1 << 4,
    /* after fmi2Error. The instance is terminated (it cannot step, be set or terminated
     * again; fmi2Reset, getters for debugging, the FMU-state functions and fmi2FreeInstance
     * remain), as the Reference FMUs do; unlike after fmi2Terminate, FMI 2.0's error state
     * also refuses fmi2GetXXXStatus (FMI 2.0, section 4.2.4, the co-simulation table). */
    ST_ERROR = 1 << 5,
    ST_FATAL = 1 << 6
} GlueState;

typedef struct ModelInstance {
    uint32_t magic;                 /* FMU_GLUE_MAGIC while alive; catches foreign pointers */
    char *instance_name;
    fmi2CallbackFunctions functions;
    int logging_on;
    int log_category[MODEL_N_LOG_CATEGORIES];
    GlueState state;
    fmi2Real start_time;
    fmi2Real stop_time;
    int stop_time_defined;
    fmi2Real time;                  /* communication point the FMU is at */
    int dirty;                      /* inputs/parameters changed since outputs were computed */
    int terminated;                 /* set by model_step (with fmi2Discard): the step is done
                                       and the model asks to end the simulation */
    ModelVariables v;
    ModelInternal s;
} ModelInstance;

/* ---- hooks implemented by each model.c ----------------------------------------------
 * model_init: (re)initialise ModelInternal from the parameters (and inputs) at
 *     m->start_time and compute the outputs at that time. Called in initialization mode
 *     whenever outputs are read after a change, and by fmi2ExitInitializationMode; it must
 *     be idempotent. Return fmi2Error (after fmu_log) for invalid parameters.
 * model_step: advance from t to t + h using the inputs as set before the step (their values
 *     at t), leaving the outputs at t + h. Return fmi2Discard to refuse the step (before
 *     changing ModelInternal: the instance stays at t, in stepFailed), or fmi2Discard with
 *     m->terminated = 1 when the step is done and the simulation should end there
 *     (fmi2GetBooleanStatus(fmi2Terminated) is then true); fmi2Error or fmi2Fatal (after
 *     fmu_log) when the model failed.
 * model_outputs: recompute outputs from ModelInternal (called after model_init/model_step).
 */
fmi2Status model_init(ModelInstance *m);
fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h);
void model_outputs(ModelInstance *m);

/* Log through the importer's logger. Errors are always reported; other statuses only when
 * debug logging is on for the matching category. */
void fmu_log(ModelInstance *m, fmi2Status status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif /* FMU_GLUE_H */
