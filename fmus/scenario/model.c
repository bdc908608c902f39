/* Scenario: position setpoint x_ref(t) and rectangular push, evaluated at the FMU time.
 * The setpoint kinds are listed in spec.py (and in the description of setpoint_kind). */
#include <math.h>

#include "fmu_glue.h"

#define PI 3.14159265358979323846

static double table_value(const ModelVariables *p, double t)
{
    const int n = p->table_n;
    int i;
    if (t <= p->table_t[0]) return p->table_x[0];
    if (t >= p->table_t[n - 1]) return p->table_x[n - 1];
    for (i = 1; i < n; i++) {
        if (t < p->table_t[i]) {
            const double t0 = p->table_t[i - 1], t1 = p->table_t[i];
            /* t0 < t < t1 here, so t1 > t0 even with repeated times (a jump) */
            return p->table_x[i - 1] + (p->table_x[i] - p->table_x[i - 1]) * (t - t0) / (t1 - t0);
        }
    }
    return p->table_x[n - 1];
}

static double setpoint(const ModelVariables *p, double t)
{
    switch (p->setpoint_kind) {
    case 0: return p->value;
    case 1: return t < p->step_time ? p->initial : p->final;
    case 2: return p->offset + p->amplitude * sin(2.0 * PI * t / p->period + p->phase);
    case 3: return p->initial + p->slope * (t > p->ramp_start ? t - p->ramp_start : 0.0);
    default: return table_value(p, t);
    }
}

/* The push is on for push_time <= t < push_time + push_duration on the communication grid:
 * the FMU time is t_k + h, which can miss a grid point by rounding (1.099 + 0.001 =
 * 1.0999999999999999 < 1.1 would add a 101st step to a 0.1 s push at 1 s), so both ends are
 * compared with a tolerance of PULSE_TOL (1 s + |t|), far below any communication step.
 * verifier.scenario.Push.value uses the same definition. */
#define PULSE_TOL 1e-9

static int push_on(const ModelVariables *p, double t)
{
    const double tol = PULSE_TOL * (1.0 + fabs(t));
    return t >= p->push_time - tol && t < p->push_time + p->push_duration - tol;
}

static void evaluate(ModelInstance *m, double t)
{
    ModelVariables *p = &m->v;
    p->x_ref = setpoint(p, t);
    p->push_force = push_on(p, t) ? p->push_amplitude : 0.0;
}

fmi2Status model_init(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    int i;
    /* each parameter's own range (setpoint_kind 0..4, table_n 0..64, period > 0,
     * push_duration >= 0) is declared in spec.py and enforced by the glue at
     * fmi2SetReal/fmi2SetInteger; here only what relates several */
    if (p->setpoint_kind == 4) {
        if (p->table_n < 1) {
            fmu_log(m, fmi2Error, "Scenario: a table setpoint (setpoint_kind 4) needs table_n "
                    ">= 1, got %d", (int)p->table_n);
            return fmi2Error;
        }
        for (i = 1; i < p->table_n; i++) {
            if (!(p->table_t[i] >= p->table_t[i - 1])) {
                fmu_log(m, fmi2Error, "Scenario: table times must not decrease "
                        "(table_t_%d < table_t_%d)", i + 1, i);
                return fmi2Error;
            }
        }
    }
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    (void)m;
    (void)t;
    (void)h;  /* outputs depend on time only: model_outputs evaluates them at m->time */
    return fmi2OK;
}

void model_outputs(ModelInstance *m) { evaluate(m, m->time); }
