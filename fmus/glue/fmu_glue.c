/* FMI 2.0 co-simulation glue: state machine, argument checks, variable access, FMU state.
 *
 * Rules the code follows (and the tests check):
 *  - every function first checks the instance pointer and that it is allowed in the current
 *    state; a violation returns fmi2Error with a logger message naming the expected states;
 *  - one place, settle(), merges a call's status and moves the state machine (the shape of
 *    the Reference FMUs' CALL macro): Discard from a step -> stepFailed, time not advanced
 *    (unless the model asked to end the simulation, having completed the step); Error ->
 *    error, a terminated instance (FMI 2.0, 2.1.3: it cannot continue; getters for
 *    debugging, the FMU state functions, fmi2Reset and fmi2FreeInstance remain, and - FMI
 *    2.0's table for the error state - not fmi2GetXXXStatus); Fatal -> fatal (only
 *    fmi2FreeInstance);
 *  - the status returned by one call only escalates (OK < Warning < Discard < Error < Fatal);
 *  - no global mutable data: several instances can live in one process;
 *  - memory comes from the importer's allocateMemory/freeMemory callbacks.
 */
#define FMU_GLUE_IMPLEMENTATION

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_glue.h"

#define FMU_GLUE_MAGIC 0x32554D46u     /* "FMU2" */
#define SNAPSHOT_MAGIC 0x50414E53u     /* "SNAP" */
#define SNAPSHOT_VERSION 2u
#define GUID_CAPACITY 48

enum { LOG_ERROR = 0, LOG_WARNING = 1, LOG_DISCARD = 2, LOG_CALLS = 3 };

#define LIVE_STATES (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | \
                     ST_TERMINATED | ST_ERROR)
#define MASK_SET_DEBUG_LOGGING LIVE_STATES
#define MASK_SETUP_EXPERIMENT ST_INSTANTIATED
#define MASK_ENTER_INIT ST_INSTANTIATED
#define MASK_EXIT_INIT ST_INIT_MODE
#define MASK_TERMINATE (ST_STEP_COMPLETE | ST_STEP_FAILED)
#define MASK_RESET LIVE_STATES
#define MASK_GET (ST_INIT_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED | ST_ERROR)
#define MASK_SET (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE)
#define MASK_GET_FMU_STATE LIVE_STATES
#define MASK_SET_FMU_STATE LIVE_STATES
#define MASK_DO_STEP ST_STEP_COMPLETE
/* not in the error state: FMI 2.0's table allows the status functions after fmi2Terminate
 * but not after fmi2Error */
#define MASK_STATUS (ST_STEP_COMPLETE | ST_STEP_FAILED | ST_TERMINATED)
#define MASK_DERIVATIVES (ST_INSTANTIATED | ST_INIT_MODE | ST_STEP_COMPLETE | ST_STEP_FAILED | \
                          ST_TERMINATED | ST_ERROR)

/* The FMU state: a flat copy of everything that defines the instance's future behaviour.
 * Plain data only, so a copy, a serialised byte string and a restore are all memcpy. */
typedef struct {
    uint32_t magic;
    uint32_t version;
    uint32_t size;
    int32_t state;
    char guid[GUID_CAPACITY];
    int32_t stop_time_defined;
    int32_t dirty;
    int32_t terminated;
    fmi2Real start_time;
    fmi2Real stop_time;
    fmi2Real time;
    ModelVariables v;
    ModelInternal s;
} Snapshot;

/* ---------------------------------------------------------------------------------------- */
static const char *state_name(GlueState s)
{
    switch (s) {
    case ST_INSTANTIATED: return "instantiated";
    case ST_INIT_MODE: return "initializationMode";
    case ST_STEP_COMPLETE: return "stepComplete";
    case ST_STEP_FAILED: return "stepFailed";
    case ST_TERMINATED: return "terminated";
    case ST_ERROR: return "error";
    case ST_FATAL: return "fatal";
    }
    return "unknown";
}

static void mask_names(int mask, char *buf, size_t n)
{
    static const GlueState all[] = {ST_INSTANTIATED, ST_INIT_MODE, ST_STEP_COMPLETE,
                                    ST_STEP_FAILED, ST_TERMINATED, ST_ERROR, ST_FATAL};
    size_t i;
    buf[0] = '\0';
    for (i = 0; i < sizeof all / sizeof all[0]; i++) {
        if (mask & all[i]) {
            if (buf[0]) strncat(buf, ", ", n - strlen(buf) - 1);
            strncat(buf, state_name(all[i]), n - strlen(buf) - 1);
        }
    }
}

static void *glue_alloc(const fmi2CallbackFunctions *f, size_t n, size_t size)
{
    if (f->allocateMemory && f->freeMemory) return f->allocateMemory(n, size);
    return calloc(n, size);
}

static void glue_free(const fmi2CallbackFunctions *f, void *p)
{
    if (!p) return;
    if (f->allocateMemory && f->freeMemory) f->freeMemory(p);
    else free(p);
}

/* The logger is printf-like; our messages are already formatted, so '%' is escaped. */
static void emit(const fmi2CallbackFunctions *f, const char *instance, fmi2Status status,
                 const char *category, const char *text)
{
    char escaped[2048];
    size_t i, j = 0;
    if (!f || !f->logger) return;
    for (i = 0; text[i] && j + 2 < sizeof escaped; i++) {
        if (text[i] == '%') escaped[j++] = '%';
        escaped[j++] = text[i];
    }
    escaped[j] = '\0';
    f->logger(f->componentEnvironment, instance ? instance : "?", status, category, escaped);
}

static void vlog(ModelInstance *m, fmi2Status status, int category, const char *fmt, va_list ap)
{
    char text[1024];
    if (status < fmi2Error && !(m->logging_on && m->log_category[category])) return;
    vsnprintf(text, sizeof text, fmt, ap);
    emit(&m->functions, m->instance_name, status, MODEL_LOG_CATEGORIES[category], text);
}

void fmu_log(ModelInstance *m, fmi2Status status, const char *fmt, ...)
{
    va_list ap;
    int category = status >= fmi2Error ? LOG_ERROR
                 : status == fmi2Discard ? LOG_DISCARD
                 : status == fmi2Warning ? LOG_WARNING : LOG_CALLS;
    va_start(ap, fmt);
    vlog(m, status, category, fmt, ap);
    va_end(ap);
}

static void log_call(ModelInstance *m, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(m, fmi2OK, LOG_CALLS, fmt, ap);
    va_end(ap);
}

/* The one place where a call's status moves the state machine. `stepping`: the status is
 * that of fmi2DoStep (Discard means stepFailed there; elsewhere Discard changes nothing).
 * Fatal is final; Error ends the instance's simulation (the error state: terminated, and
 * without the status functions). */
static fmi2Status settle(ModelInstance *m, fmi2Status status, int stepping)
{
    if (status >= fmi2Fatal) m->state = ST_FATAL;
    else if (status >= fmi2Error) {
        if (m->state != ST_FATAL) m->state = ST_ERROR;
    } else if (status == fmi2Discard && stepping) m->state = ST_STEP_FAILED;
    return status;
}

/* Log an error (or, with status fmi2Fatal, a fatal error) of function fn and settle it;
 * fail() and fatal() name the two statuses. */
static fmi2Status fail_with(ModelInstance *m, fmi2Status status, const char *fn,
                            const char *fmt, ...)
{
    char text[900];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    fmu_log(m, status, "%s: %s", fn, text);
    return settle(m, status, 0);
}

#define fail(m, fn, ...) fail_with((m), fmi2Error, (fn), __VA_ARGS__)
#define fatal(m, fn, ...) fail_with((m), fmi2Fatal, (fn), __VA_ARGS__)

static ModelInstance *instance_of(fmi2Component c)
{
    ModelInstance *m = (ModelInstance *)c;
    if (!m || m->magic != FMU_GLUE_MAGIC) return NULL;
    return m;
}

static int allowed(ModelInstance *m, const char *fn, int mask)
{
    char names[200];
    if (m->state & mask) return 1;
    mask_names(mask, names, sizeof names);
    fail(m, fn, "not allowed in state %s; expected one of: %s", state_name(m->state), names);
    return 0;
}

/* Common prologue: valid instance, allowed state. */
#define ENTER(c, fn, mask)                                   \
    ModelInstance *m = instance_of(c);                       \
    if (!m) return fmi2Error;                                \
    if (!allowed(m, fn, mask)) return fmi2Error;

#define REQUIRE_PTR(p, fn, what)                                                   \
    do {                                                                           \
        if (!(p)) return fail(m, fn, "argument %s must not be NULL", what);        \
    } while (0)

/* ---- platform and version --------------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    size_t i;
    int k;
    ENTER(c, "fmi2SetDebugLogging", MASK_SET_DEBUG_LOGGING)
    if (nCategories > 0 && !categories)
        return fail(m, "fmi2SetDebugLogging", "categories must not be NULL when nCategories > 0");
    for (i = 0; i < nCategories; i++) {
        int found = 0;
        if (!categories[i])
            return fail(m, "fmi2SetDebugLogging", "category %u is NULL", (unsigned)i);
        for (k = 0; k < MODEL_N_LOG_CATEGORIES; k++)
            if (strcmp(categories[i], MODEL_LOG_CATEGORIES[k]) == 0) found = 1;
        if (!found)
            return fail(m, "fmi2SetDebugLogging",
                        "unknown log category '%s'; expected logStatusError, logStatusWarning, "
                        "logStatusDiscard or logCalls", categories[i]);
    }
    for (k = 0; k < MODEL_N_LOG_CATEGORIES; k++) {
        if (nCategories == 0) {
            m->log_category[k] = loggingOn != fmi2False;
        } else {
            for (i = 0; i < nCategories; i++)
                if (strcmp(categories[i], MODEL_LOG_CATEGORIES[k]) == 0)
                    m->log_category[k] = loggingOn != fmi2False;
        }
    }
    /* logging is on while any category is on */
    m->logging_on = 0;
    for (k = 0; k < MODEL_N_LOG_CATEGORIES; k++) m->logging_on |= m->log_category[k];
    return fmi2OK;
}

/* ---- life cycle ------------------------------------------------------------------------- */
static void reset_values(ModelInstance *m)
{
    memset(&m->v, 0, sizeof m->v);
    memset(&m->s, 0, sizeof m->s);
    model_set_start_values(&m->v);
    m->start_time = 0.0;
    m->stop_time = 0.0;
    m->stop_time_defined = 0;
    m->time = 0.0;
    m->dirty = 1;
    m->terminated = 0;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    ModelInstance *m;
    size_t len;
    int k;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL;
    if (!instanceName || !instanceName[0]) {
        emit(functions, "?", fmi2Error, "logStatusError",
             "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        emit(functions, instanceName, fmi2Error, "logStatusError",
             "fmi2Instantiate: this FMU supports only fmi2CoSimulation");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        char text[256];
        snprintf(text, sizeof text, "fmi2Instantiate: GUID '%s' does not match the binary's %s",
                 fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        emit(functions, instanceName, fmi2Error, "logStatusError", text);
        return NULL;
    }
    m = (ModelInstance *)glue_alloc(functions, 1, sizeof(ModelInstance));
    if (!m) {
        emit(functions, instanceName, fmi2Error, "logStatusError",
             "fmi2Instantiate: out of memory");
        return NULL;
    }
    memset(m, 0, sizeof *m);  /* also zeroes padding, so FMU states serialise identically */
    m->functions = *functions;
    len = strlen(instanceName);
    m->instance_name = (char *)glue_alloc(functions, len + 1, 1);
    if (!m->instance_name) {
        glue_free(functions, m);
        return NULL;
    }
    memcpy(m->instance_name, instanceName, len + 1);
    m->logging_on = loggingOn != fmi2False;
    for (k = 0; k < MODEL_N_LOG_CATEGORIES; k++) m->log_category[k] = m->logging_on;
    m->state = ST_INSTANTIATED;
    reset_values(m);
    m->magic = FMU_GLUE_MAGIC;
    log_call(m, "fmi2Instantiate(%s)", instanceName);
    return m;
}

void fmi2FreeInstance(fmi2Component c)
{
    ModelInstance *m = instance_of(c);
    fmi2CallbackFunctions f;
    if (!m) return;
    log_call(m, "fmi2FreeInstance");
    f = m->functions;
    m->magic = 0;
    glue_free(&f, m->instance_name);
    glue_free(&f, m);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime)
{
    ENTER(c, "fmi2SetupExperiment", MASK_SETUP_EXPERIMENT)
    (void)toleranceDefined;
    (void)tolerance;  /* fixed-step models: the accuracy is set by their parameters */
    log_call(m, "fmi2SetupExperiment(startTime=%.17g, stopTimeDefined=%d, stopTime=%.17g)",
             startTime, stopTimeDefined, stopTime);
    if (!isfinite(startTime))
        return fail(m, "fmi2SetupExperiment", "startTime must be finite");
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return fail(m, "fmi2SetupExperiment",
                    "stopTime (%.17g) must be finite and >= startTime (%.17g)", stopTime,
                    startTime);
    m->start_time = startTime;
    m->time = startTime;
    m->stop_time_defined = stopTimeDefined != fmi2False;
    m->stop_time = stopTime;
    m->dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ENTER(c, "fmi2EnterInitializationMode", MASK_ENTER_INIT)
    log_call(m, "fmi2EnterInitializationMode");
    m->state = ST_INIT_MODE;
    m->time = m->start_time;
    m->dirty = 1;
    return fmi2OK;
}

/* In initialization mode outputs follow the parameters and inputs set so far. */
static fmi2Status refresh(ModelInstance *m, const char *fn)
{
    fmi2Status status;
    if (m->state != ST_INIT_MODE || !m->dirty) return fmi2OK;
    status = model_init(m);
    if (status >= fmi2Error) return fail(m, fn, "the model could not be initialised");
    model_outputs(m);
    m->dirty = 0;
    return status;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    fmi2Status status;
    ENTER(c, "fmi2ExitInitializationMode", MASK_EXIT_INIT)
    log_call(m, "fmi2ExitInitializationMode");
    m->dirty = 1;  /* initialise from scratch: model_init is idempotent */
    status = refresh(m, "fmi2ExitInitializationMode");
    if (status >= fmi2Error) return status;
    m->state = ST_STEP_COMPLETE;
    return status;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    ENTER(c, "fmi2Terminate", MASK_TERMINATE)
    log_call(m, "fmi2Terminate");
    m->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    ENTER(c, "fmi2Reset", MASK_RESET)
    log_call(m, "fmi2Reset");
    reset_values(m);
    m->state = ST_INSTANTIATED;
    return fmi2OK;
}

/* ---- variable access -------------------------------------------------------------------- */
static const char *type_name(VarType t)
{
    return t == VT_REAL ? "Real" : t == VT_INTEGER ? "Integer" : "Boolean";
}

static const char *causality_name(VarCausality c)
{
    switch (c) {
    case CA_PARAMETER: return "parameter";
    case CA_INPUT: return "input";
    case CA_OUTPUT: return "output";
    case CA_LOCAL: return "local";
    }
    return "?";
}

static const VarInfo *lookup(ModelInstance *m, const char *fn, fmi2ValueReference vr,
                             VarType type)
{
    const VarInfo *info;
    if (vr >= MODEL_N_VARIABLES) {
        fail(m, fn, "value reference %u does not exist (this FMU has 0..%u)", vr,
             (unsigned)(MODEL_N_VARIABLES - 1));
        return NULL;
    }
    info = &MODEL_VARIABLE_INFO[vr];
    if (info->type != type) {
        fail(m, fn, "value reference %u is the %s variable '%s', not a %s", vr,
             type_name(info->type), info->name, type_name(type));
        return NULL;
    }
    return info;
}

/* FMI 2.0 table 4.2.4: what may be set in which state. */
static int settable(ModelInstance *m, const char *fn, const VarInfo *info)
{
    if (info->causality == CA_OUTPUT || info->causality == CA_LOCAL) {
        fail(m, fn, "'%s' is a calculated %s and cannot be set", info->name,
             causality_name(info->causality));
        return 0;
    }
    if (m->state == ST_STEP_COMPLETE && info->causality == CA_PARAMETER &&
        info->variability == VA_FIXED) {
        fail(m, fn, "'%s' is a fixed parameter; set it before fmi2ExitInitializationMode",
             info->name);
        return 0;
    }
    return 1;
}

#define VALUE_PTR(m, info, T) ((T *)((char *)&(m)->v + (info)->offset))

/* Shortest of %.15g / %.17g that reads back as the same double (0.1, not 0.10000000000000001). */
static const char *number_text(double x, char *buf, size_t n)
{
    snprintf(buf, n, "%.15g", x);
    if (strtod(buf, NULL) != x) snprintf(buf, n, "%.17g", x);
    return buf;
}

/* The one range check of the FMU: the bounds generated from the spec (modelDescription.xml
 * min/max). Returns 0 and sets `why` ("must be > 0") when `value` is outside them; NaN is
 * outside any bound. */
static int within_bounds(const VarInfo *info, double value, char *why, size_t n)
{
    char num[40];
    if (info->bounds & HAS_MIN) {
        const int strict = (info->bounds & MIN_EXCLUSIVE) != 0;
        if (!(strict ? value > info->min : value >= info->min)) {
            snprintf(why, n, "must be %s %s", strict ? ">" : ">=",
                     number_text(info->min, num, sizeof num));
            return 0;
        }
    }
    if (info->bounds & HAS_MAX) {
        const int strict = (info->bounds & MAX_EXCLUSIVE) != 0;
        if (!(strict ? value < info->max : value <= info->max)) {
            snprintf(why, n, "must be %s %s", strict ? "<" : "<=",
                     number_text(info->max, num, sizeof num));
            return 0;
        }
    }
    return 1;
}

static int value_accepted(ModelInstance *m, const char *fn, const VarInfo *info, double value)
{
    char why[80], num[40];
    if (!info->bounds || within_bounds(info, value, why, sizeof why)) return 1;
    fail(m, fn, "'%s' = %s is out of range: %s %s (the bound declared in "
         "modelDescription.xml); nothing was set", info->name,
         number_text(value, num, sizeof num), info->name, why);
    return 0;
}

#define GETTER(NAME, VT, T)                                                                    \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, T value[])     \
    {                                                                                          \
        size_t i;                                                                              \
        fmi2Status status;                                                                     \
        ENTER(c, #NAME, MASK_GET)                                                              \
        if (nvr == 0) return fmi2OK;                                                           \
        REQUIRE_PTR(vr, #NAME, "vr");                                                          \
        REQUIRE_PTR(value, #NAME, "value");                                                    \
        status = refresh(m, #NAME);                                                            \
        if (status >= fmi2Error) return status;                                                \
        for (i = 0; i < nvr; i++) {                                                            \
            const VarInfo *info = lookup(m, #NAME, vr[i], VT);                                 \
            if (!info) return fmi2Error;                                                       \
            value[i] = *VALUE_PTR(m, info, T);                                                 \
        }                                                                                      \
        return status;                                                                         \
    }

GETTER(fmi2GetReal, VT_REAL, fmi2Real)
GETTER(fmi2GetInteger, VT_INTEGER, fmi2Integer)
GETTER(fmi2GetBoolean, VT_BOOLEAN, fmi2Boolean)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    ENTER(c, "fmi2GetString", MASK_GET)
    (void)vr;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(m, "fmi2GetString", "this FMU has no String variables");
}

/* Values are checked for the whole call (type, causality and state, then the bounds) before
 * any is written, so a failing call changes nothing. Booleans are normalised to
 * fmi2True/fmi2False. */
#define SETTER(NAME, VT, T, CONVERT)                                                           \
    fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,                \
                    const T value[])                                                           \
    {                                                                                          \
        size_t i;                                                                              \
        ENTER(c, #NAME, MASK_SET)                                                              \
        if (nvr == 0) return fmi2OK;                                                           \
        REQUIRE_PTR(vr, #NAME, "vr");                                                          \
        REQUIRE_PTR(value, #NAME, "value");                                                    \
        for (i = 0; i < nvr; i++) {                                                            \
            const VarInfo *info = lookup(m, #NAME, vr[i], VT);                                 \
            if (!info || !settable(m, #NAME, info)) return fmi2Error;                          \
            if (VT != VT_BOOLEAN && !value_accepted(m, #NAME, info, (double)value[i]))         \
                return fmi2Error;                                                              \
        }                                                                                      \
        for (i = 0; i < nvr; i++) {                                                            \
            const VarInfo *info = &MODEL_VARIABLE_INFO[vr[i]];                                 \
            *VALUE_PTR(m, info, T) = CONVERT(value[i]);                                        \
        }                                                                                      \
        m->dirty = 1;                                                                          \
        return fmi2OK;                                                                         \
    }

#define AS_IS(x) (x)
#define AS_BOOL(x) ((x) != fmi2False ? fmi2True : fmi2False)

SETTER(fmi2SetReal, VT_REAL, fmi2Real, AS_IS)
SETTER(fmi2SetInteger, VT_INTEGER, fmi2Integer, AS_IS)
SETTER(fmi2SetBoolean, VT_BOOLEAN, fmi2Boolean, AS_BOOL)

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    ENTER(c, "fmi2SetString", MASK_SET)
    (void)vr;
    (void)value;
    if (nvr == 0) return fmi2OK;
    return fail(m, "fmi2SetString", "this FMU has no String variables");
}

/* ---- FMU state -------------------------------------------------------------------------- */
static void snapshot_fill(const ModelInstance *m, Snapshot *s)
{
    memset(s, 0, sizeof *s);
    s->magic = SNAPSHOT_MAGIC;
    s->version = SNAPSHOT_VERSION;
    s->size = (uint32_t)sizeof(Snapshot);
    s->state = (int32_t)m->state;
    strncpy(s->guid, MODEL_GUID, GUID_CAPACITY - 1);
    s->stop_time_defined = m->stop_time_defined;
    s->dirty = m->dirty;
    s->terminated = m->terminated;
    s->start_time = m->start_time;
    s->stop_time = m->stop_time;
    s->time = m->time;
    memcpy(&s->v, &m->v, sizeof s->v);
    memcpy(&s->s, &m->s, sizeof s->s);
}

static int snapshot_valid(ModelInstance *m, const char *fn, const Snapshot *s)
{
    if (s->magic != SNAPSHOT_MAGIC || s->version != SNAPSHOT_VERSION ||
        s->size != sizeof(Snapshot)) {
        fail(m, fn, "not an FMU state of this FMU (bad header)");
        return 0;
    }
    if (strncmp(s->guid, MODEL_GUID, GUID_CAPACITY) != 0) {
        fail(m, fn, "FMU state belongs to an FMU with GUID %.40s, not %s", s->guid, MODEL_GUID);
        return 0;
    }
    /* exactly one bit, and a live one: a word with several bits set would pass every
     * "allowed in" mask that contains one of them (e.g. fmi2DoStep before initialization) */
    {
        const uint32_t st = (uint32_t)s->state;
        if (st == 0 || (st & ~(uint32_t)LIVE_STATES) || (st & (st - 1))) {
            fail(m, fn, "FMU state holds an invalid machine state %d (one live state expected)",
                 (int)s->state);
            return 0;
        }
    }
    /* the variables too: a restored state must not bring in what fmi2SetXXX refuses */
    {
        size_t i;
        char why[80], num[40];
        for (i = 0; i < MODEL_N_VARIABLES; i++) {
            const VarInfo *info = &MODEL_VARIABLE_INFO[i];
            const char *at = (const char *)&s->v + info->offset;
            double value;
            if (!info->bounds || info->type == VT_BOOLEAN) continue;
            value = info->type == VT_REAL ? *(const fmi2Real *)at : *(const fmi2Integer *)at;
            if (!within_bounds(info, value, why, sizeof why)) {
                fail(m, fn, "FMU state holds '%s' = %s, which %s", info->name,
                     number_text(value, num, sizeof num), why);
                return 0;
            }
        }
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Snapshot *s;
    ENTER(c, "fmi2GetFMUstate", MASK_GET_FMU_STATE)
    REQUIRE_PTR(FMUstate, "fmi2GetFMUstate", "FMUstate");
    s = (Snapshot *)*FMUstate;
    if (s && s->magic != SNAPSHOT_MAGIC)
        return fail(m, "fmi2GetFMUstate", "*FMUstate is neither NULL nor an FMU state of this FMU");
    if (!s) {
        s = (Snapshot *)glue_alloc(&m->functions, 1, sizeof(Snapshot));
        if (!s) return fail(m, "fmi2GetFMUstate", "out of memory");
    }
    snapshot_fill(m, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    const Snapshot *s = (const Snapshot *)FMUstate;
    ENTER(c, "fmi2SetFMUstate", MASK_SET_FMU_STATE)
    REQUIRE_PTR(FMUstate, "fmi2SetFMUstate", "FMUstate");
    if (!snapshot_valid(m, "fmi2SetFMUstate", s)) return fmi2Error;
    m->state = (GlueState)s->state;
    m->stop_time_defined = s->stop_time_defined;
    m->dirty = s->dirty;
    m->terminated = s->terminated;
    m->start_time = s->start_time;
    m->stop_time = s->stop_time;
    m->time = s->time;
    memcpy(&m->v, &s->v, sizeof m->v);
    memcpy(&m->s, &s->s, sizeof m->s);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Snapshot *s;
    ENTER(c, "fmi2FreeFMUstate", MASK_GET_FMU_STATE)
    REQUIRE_PTR(FMUstate, "fmi2FreeFMUstate", "FMUstate");
    s = (Snapshot *)*FMUstate;
    if (!s) return fmi2OK;
    if (s->magic != SNAPSHOT_MAGIC)
        return fail(m, "fmi2FreeFMUstate", "not an FMU state of this FMU");
    s->magic = 0;
    glue_free(&m->functions, s);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    ENTER(c, "fmi2SerializedFMUstateSize", MASK_GET_FMU_STATE)
    REQUIRE_PTR(FMUstate, "fmi2SerializedFMUstateSize", "FMUstate");
    REQUIRE_PTR(size, "fmi2SerializedFMUstateSize", "size");
    if (!snapshot_valid(m, "fmi2SerializedFMUstateSize", (const Snapshot *)FMUstate))
        return fmi2Error;
    *size = sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    ENTER(c, "fmi2SerializeFMUstate", MASK_GET_FMU_STATE)
    REQUIRE_PTR(FMUstate, "fmi2SerializeFMUstate", "FMUstate");
    REQUIRE_PTR(serializedState, "fmi2SerializeFMUstate", "serializedState");
    if (!snapshot_valid(m, "fmi2SerializeFMUstate", (const Snapshot *)FMUstate)) return fmi2Error;
    if (size < sizeof(Snapshot))
        return fail(m, "fmi2SerializeFMUstate", "buffer of %u bytes is too small; need %u",
                    (unsigned)size, (unsigned)sizeof(Snapshot));
    memcpy(serializedState, FMUstate, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    Snapshot tmp, *s;
    ENTER(c, "fmi2DeSerializeFMUstate", MASK_SET_FMU_STATE)
    REQUIRE_PTR(serializedState, "fmi2DeSerializeFMUstate", "serializedState");
    REQUIRE_PTR(FMUstate, "fmi2DeSerializeFMUstate", "FMUstate");
    if (size != sizeof(Snapshot))
        return fail(m, "fmi2DeSerializeFMUstate", "expected %u bytes, got %u",
                    (unsigned)sizeof(Snapshot), (unsigned)size);
    memcpy(&tmp, serializedState, sizeof tmp);
    if (!snapshot_valid(m, "fmi2DeSerializeFMUstate", &tmp)) return fmi2Error;
    s = (Snapshot *)*FMUstate;
    if (s && s->magic != SNAPSHOT_MAGIC)
        return fail(m, "fmi2DeSerializeFMUstate",
                    "*FMUstate is neither NULL nor an FMU state of this FMU");
    if (!s) {
        s = (Snapshot *)glue_alloc(&m->functions, 1, sizeof(Snapshot));
        if (!s) return fail(m, "fmi2DeSerializeFMUstate", "out of memory");
    }
    memcpy(s, &tmp, sizeof tmp);
    *FMUstate = s;
    return fmi2OK;
}

/* ---- unsupported capabilities (flags false in modelDescription.xml) ----------------------- */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    ENTER(c, "fmi2GetDirectionalDerivative", MASK_DERIVATIVES)
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown;
    (void)dvUnknown;
    return fail(m, "fmi2GetDirectionalDerivative",
                "not supported (providesDirectionalDerivative=\"false\")");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    ENTER(c, "fmi2SetRealInputDerivatives", MASK_DERIVATIVES)
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail(m, "fmi2SetRealInputDerivatives",
                "not supported (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    ENTER(c, "fmi2GetRealOutputDerivatives", MASK_DERIVATIVES)
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail(m, "fmi2GetRealOutputDerivatives",
                "not supported (maxOutputDerivativeOrder=\"0\")");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    ENTER(c, "fmi2CancelStep", MASK_DO_STEP)
    return fail(m, "fmi2CancelStep", "not supported: steps run synchronously "
                "(canRunAsynchronuously=\"false\")");
}

/* ---- stepping ----------------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    fmi2Real t = currentCommunicationPoint, h = communicationStepSize, tol;
    fmi2Status status;
    ENTER(c, "fmi2DoStep", MASK_DO_STEP)
    (void)noSetFMUStatePriorToCurrentPoint;
    log_call(m, "fmi2DoStep(currentCommunicationPoint=%.17g, communicationStepSize=%.17g)", t, h);
    if (!(isfinite(h) && h > 0.0))
        return fail(m, "fmi2DoStep", "communicationStepSize must be finite and > 0, got %.17g", h);
    if (!isfinite(t))
        return fail(m, "fmi2DoStep", "currentCommunicationPoint must be finite");
    /* The master's time must be where the previous step ended (or the start time). The
     * tolerance is relative to the step, plus a few ulps of the time for rounding. */
    tol = 1e-6 * h + 16.0 * DBL_EPSILON * fabs(m->time);
    if (fabs(t - m->time) > tol)
        return fail(m, "fmi2DoStep",
                    "currentCommunicationPoint %.17g does not match the FMU time %.17g "
                    "(expected the end of the previous step)", t, m->time);
    if (m->stop_time_defined && t + h > m->stop_time + tol)
        return fail(m, "fmi2DoStep", "the step would end at %.17g, after stopTime %.17g", t + h,
                    m->stop_time);
    m->terminated = 0;
    status = model_step(m, t, h);
    if (status >= fmi2Fatal) return fatal(m, "fmi2DoStep", "the model failed fatally at t=%.17g", t);
    if (status >= fmi2Error) return fail(m, "fmi2DoStep", "the model failed at t=%.17g", t);
    if (status == fmi2Discard && !m->terminated) {
        /* the step was not done: the FMU stays at t (fmi2LastSuccessfulTime) */
        fmu_log(m, fmi2Discard, "fmi2DoStep: the model discarded the step from t=%.17g", t);
        return settle(m, status, 1);
    }
    /* done (or done and the model asks to end the simulation: Discard + fmi2Terminated) */
    m->time = t + h;
    model_outputs(m);
    m->dirty = 0;
    return settle(m, status, 1);
}

/* ---- status ------------------------------------------------------------------------------- */
static fmi2Status no_status(ModelInstance *m, const char *fn)
{
    fmu_log(m, fmi2Discard, "%s: no asynchronous step is pending; nothing to report", fn);
    return fmi2Discard;
}

/* The five status getters in one shape: the state, the pointer, then the one status kind a
 * getter answers (ANSWERS is false for the getters that answer none); every other kind has
 * nothing to report, since steps run synchronously. */
#define STATUS_GETTER(NAME, T, ANSWERS, VALUE)                                                 \
    fmi2Status NAME(fmi2Component c, const fmi2StatusKind s, T *value)                         \
    {                                                                                          \
        ENTER(c, #NAME, MASK_STATUS)                                                           \
        REQUIRE_PTR(value, #NAME, "value");                                                    \
        if (ANSWERS) {                                                                         \
            *value = (VALUE);                                                                  \
            return fmi2OK;                                                                     \
        }                                                                                      \
        return no_status(m, #NAME);                                                            \
    }

STATUS_GETTER(fmi2GetStatus, fmi2Status, 0, fmi2OK)
STATUS_GETTER(fmi2GetRealStatus, fmi2Real, s == fmi2LastSuccessfulTime, m->time)
STATUS_GETTER(fmi2GetIntegerStatus, fmi2Integer, 0, 0)
/* fmi2Terminated is true after a step whose model asked to end the simulation */
STATUS_GETTER(fmi2GetBooleanStatus, fmi2Boolean, s == fmi2Terminated,
              m->terminated ? fmi2True : fmi2False)
STATUS_GETTER(fmi2GetStringStatus, fmi2String, 0, NULL)
