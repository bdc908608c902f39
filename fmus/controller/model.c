/* Controller: discrete LQG at `period` (see spec.py for the equations).
 *
 * Sample 0 (at the start time) is taken in initialization mode, on the inputs at t0 that the
 * master resolves there, and committed: its torque is the one the plant gets over the first
 * step and its prediction is the prior of sample 1. fmi2DoStep(t, h) then takes every sample
 * instant t0 + k period in (t, t + h] on the inputs set before the step, held over the step:
 * under Gauss-Seidel (sensors before controller) those are the readings at t + h, so each
 * sample uses the measurement of its own instant and the loop has no added latency; under
 * Jacobi they are the readings at t, one step old (the scheme's delay). torque_cmd and the
 * estimate are held between samples.
 */
#include <math.h>

#include "fmu_glue.h"
#include "fmu_steps.h"

static void measure(const ModelVariables *p, double y[3])
{
    const double ax = p->accel_x_raw / p->accel_sensitivity;
    const double az = p->accel_z_raw / p->accel_sensitivity;
    /* encoder on the motor shaft, stator on the chassis: x_enc = x_t - r_w theta */
    y[0] = p->r_w * (double)p->encoder_counts * p->encoder_resolution / p->gear_ratio;
    y[1] = atan2(-ax, az);
    y[2] = p->gyro_raw / p->gyro_sensitivity;
}

static void control_sample(const ModelVariables *p, ModelInternal *s)
{
    double y[3], innovation[3], xhat[4], u = 0.0;
    int i, j;
    measure(p, y);
    if (p->full_state) {
        xhat[0] = p->x_t;
        xhat[1] = p->theta;
        xhat[2] = p->x_t_dot;
        xhat[3] = p->theta_dot;
    } else {
        for (i = 0; i < 3; i++) {
            innovation[i] = y[i];
            for (j = 0; j < 4; j++) innovation[i] -= p->C[i][j] * s->xpred[j];
        }
        for (i = 0; i < 4; i++) {
            xhat[i] = s->xpred[i];
            for (j = 0; j < 3; j++) xhat[i] += p->M[i][j] * innovation[j];
        }
    }
    u = -p->K[0] * (xhat[0] - p->x_ref);
    for (j = 1; j < 4; j++) u -= p->K[j] * xhat[j];
    for (i = 0; i < 4; i++) {
        s->xpred[i] = p->Bd[i] * u;
        for (j = 0; j < 4; j++) s->xpred[i] += p->Ad[i][j] * xhat[j];
    }
    s->u = u;
    for (i = 0; i < 4; i++) s->xhat[i] = xhat[i];
    for (i = 0; i < 3; i++) s->y[i] = y[i];
}

static fmi2Status check(ModelInstance *m)
{
    const ModelVariables *p = &m->v;
    const char *bad = NULL;
    /* the parameters' ranges (period > 0, ...) are declared in spec.py and enforced by the
     * glue at fmi2SetReal/fmi2SetInteger; inputs have no declared range, only this */
    if (!(isfinite(p->x_ref) && isfinite(p->x_t) && isfinite(p->theta) &&
               isfinite(p->x_t_dot) && isfinite(p->theta_dot)))
        bad = "Real inputs must be finite";
    if (bad) {
        fmu_log(m, fmi2Error, "Controller: %s", bad);
        return fmi2Error;
    }
    return fmi2OK;
}

/* Idempotent: every call starts again from xhat0 with the inputs as they are now. */
fmi2Status model_init(ModelInstance *m)
{
    int i;
    if (check(m) != fmi2OK) return fmi2Error;
    for (i = 0; i < 4; i++) m->s.xpred[i] = m->v.xhat0[i];
    control_sample(&m->v, &m->s);
    m->s.next_k = 1;
    return fmi2OK;
}

fmi2Status model_step(ModelInstance *m, fmi2Real t, fmi2Real h)
{
    const double T = m->v.period;
    double ts;
    if (check(m) != fmi2OK) return fmi2Error;
    if (!samples_within_bound(m, "Controller", "period", T, m->s.next_k, t, h))
        return fmi2Error;
    while (sample_due(m, T, m->s.next_k, t + h, &ts)) {
        control_sample(&m->v, &m->s);
        m->s.next_k++;
    }
    return fmi2OK;
}

void model_outputs(ModelInstance *m)
{
    int i;
    m->v.torque_cmd = m->s.u;
    for (i = 0; i < 4; i++) m->v.xhat[i] = m->s.xhat[i];
    for (i = 0; i < 3; i++) m->v.y[i] = m->s.y[i];
}
