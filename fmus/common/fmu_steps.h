/* The step arithmetic several models share, written once: how a communication step is cut
 * into equal fixed sub-steps (Plant, PlantHiFi) and which sample instants t0 + k period fall
 * in it (Sensors, Controller). Both are bounded per fmi2DoStep and checked before any work is
 * done, so a huge step or a tiny max_step or period is refused with fmi2Error instead of
 * hanging the importer (README.md, FMUs). Included by model.c after fmu_glue.h; the functions
 * are static inline, so a model that uses only some of them compiles without warnings. */
#ifndef FMU_STEPS_H
#define FMU_STEPS_H

#include <math.h>
#include <stdint.h>

#include "fmu_glue.h"

#define MAX_SAMPLES_PER_STEP 1000000

/* The number n >= 1 of equal sub-steps of at most max_step that make up a step h, or 0 (with
 * fmi2Error logged) when more than `limit` would be needed. The small margin keeps
 * h = k max_step from rounding up to k + 1 sub-steps. */
static inline long substep_count(ModelInstance *m, const char *model, double h, double max_step,
                                 long limit)
{
    double n_real = ceil(h / max_step * (1.0 - 1e-12));
    if (n_real < 1.0) n_real = 1.0;
    if (!(n_real <= (double)limit)) {
        fmu_log(m, fmi2Error, "%s: step %g s needs %.3g RK4 sub-steps of max_step %g s, more "
                "than the maximum %ld per fmi2DoStep (reduce the step or raise max_step)",
                model, h, n_real, max_step, limit);
        return 0;
    }
    return (long)n_real;
}

/* fmi2OK while the n states are finite, else fmi2Error logged (the integration diverged). */
static inline fmi2Status states_finite(ModelInstance *m, const char *model, const double *x,
                                       int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(x[i])) {
            fmu_log(m, fmi2Error, "%s: the state is no longer finite; reduce max_step", model);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

/* Sample instants are t0 + k period, k = 0, 1, ...; one at most 1e-7 period after the end of
 * a step still belongs to it (rounding of t + h must not push it into the next step). */
#define SAMPLE_EPS(period) (1e-7 * (period))

/* Whether the samples from k = next_k up to the end t + h of a step are at most
 * MAX_SAMPLES_PER_STEP; else fmi2Error is logged, before any sample is taken. `period_name`
 * names the period parameter in the message. */
static inline int samples_within_bound(ModelInstance *m, const char *model,
                                       const char *period_name, double period, int64_t next_k,
                                       double t, double h)
{
    const double due = (t + h + SAMPLE_EPS(period) - m->start_time) / period - (double)next_k;
    if (!(due <= MAX_SAMPLES_PER_STEP)) {
        fmu_log(m, fmi2Error, "%s: step %g s needs %.3g samples of %s %g s, more than the "
                "maximum %d per fmi2DoStep", model, h, due, period_name, period,
                MAX_SAMPLES_PER_STEP);
        return 0;
    }
    return 1;
}

/* Whether sample next_k is due in the step ending at t_end; its instant in *ts. */
static inline int sample_due(const ModelInstance *m, double period, int64_t next_k,
                             double t_end, double *ts)
{
    *ts = m->start_time + (double)next_k * period;
    return *ts <= t_end + SAMPLE_EPS(period);
}

#endif
