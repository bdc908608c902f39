/* The fixed-step co-simulation loop in C: the same calls, in the same order, as the Python
 * reference loop of verifier/master/loop.py (read its docstring for the rules).
 *
 * Python prepares everything (verifier/master/kernel.py): per component the FMI function
 * pointers taken from the loaded FMU library, value-reference arrays, one value buffer per
 * type laid out [outputs..., connected inputs...], the routes (copy, or factor and offset
 * for a unit conversion) and one chunk array per type receiving the rows logged at each
 * communication point. vk_run() then runs a chunk of macro steps without returning to
 * Python; Python hands the chunk to the observers (log writer, recorder) and calls again.
 *
 * For each macro step k (t = t0 + k h):
 *   1. the start routes are applied;
 *   2. per component in order: its values are copied into row k - k_first of its chunk
 *      arrays (the log-alignment rule), its "before" routes are applied, then
 *      fmi2SetReal/Integer/Boolean of its connected inputs, fmi2DoStep(t, h),
 *      fmi2GetReal/Integer/Boolean of its outputs;
 *   3. the stop flag (a declared Boolean output) is read.
 * Every status is checked: Warning calls back into Python (which records it with the FMU's
 * latest message) and the loop goes on; any other non-OK status stops the loop with the
 * step, component and function in *failure.
 *
 * vk_where holds the component position and function id of the FMI call in progress
 * (-1 outside calls), so a crash handler can name the FMU and the call.
 */
#define _POSIX_C_SOURCE 199309L  /* clock_gettime */
#include <stddef.h>
#include <string.h>
#include <time.h>

#if defined(_WIN32)
#define VK_EXPORT __declspec(dllexport)
#else
#define VK_EXPORT __attribute__((visibility("default")))
#endif

typedef int fmiStatus;
typedef fmiStatus (*SetRealF)(void *, const unsigned int *, size_t, const double *);
typedef fmiStatus (*SetIntF)(void *, const unsigned int *, size_t, const int *);
typedef fmiStatus (*GetRealF)(void *, const unsigned int *, size_t, double *);
typedef fmiStatus (*GetIntF)(void *, const unsigned int *, size_t, int *);
typedef fmiStatus (*DoStepF)(void *, double, double, int);
typedef void (*WarnF)(long long k, int position, int function);

/* function ids, shared with kernel.py (FUNCTIONS) */
enum { F_SET_REAL, F_SET_INTEGER, F_SET_BOOLEAN, F_DO_STEP, F_GET_REAL, F_GET_INTEGER,
       F_GET_BOOLEAN };

enum { R_REAL, R_REAL_TF, R_INT };

typedef struct {
    int kind;            /* R_REAL, R_REAL_TF (y = x * factor + offset) or R_INT */
    int pad;
    void *dst;
    const void *src;
    double factor, offset;
} Route;

typedef struct {
    void *component;
    void *set[3];        /* fmi2SetReal, fmi2SetInteger, fmi2SetBoolean (NULL: no inputs) */
    void *get[3];        /* fmi2GetReal, ... (NULL: no outputs) */
    void *do_step;
    const unsigned int *vr_out[3];
    const unsigned int *vr_in[3];
    long long n_out[3];
    long long n_in[3];
    void *vals[3];       /* [outputs..., inputs...] of each type; double or int */
    void *chunk[3];      /* rows of n_out + n_in values */
    const Route *before;
    long long n_before;
} Comp;

typedef struct {
    long long k;
    int position;
    int function;
    int status;
    int pad;
} Failure;

VK_EXPORT volatile int vk_where[2] = {-1, -1};

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void apply(const Route *r, long long n)
{
    for (long long i = 0; i < n; i++, r++) {
        switch (r->kind) {
        case R_REAL:
            *(double *)r->dst = *(const double *)r->src;
            break;
        case R_REAL_TF: {
            /* two roundings, as Python's s * f + o (no fused multiply-add: -ffp-contract=off) */
            double y = *(const double *)r->src * r->factor;
            *(double *)r->dst = y + r->offset;
            break;
        }
        default:
            *(int *)r->dst = *(const int *)r->src;
        }
    }
}

VK_EXPORT long long vk_run(const Comp *comps, int n_comps, const Route *start, long long n_start,
                           long long k_first, long long k_end, double t0, double h,
                           const int *stop_flag, WarnF on_warning, Failure *failure,
                           double *fmu_time)
{
    static const size_t size[3] = {sizeof(double), sizeof(int), sizeof(int)};
    for (long long k = k_first; k < k_end; k++) {
        const double t = t0 + (double)k * h;
        const long long row = k - k_first;
        apply(start, n_start);
        for (int pos = 0; pos < n_comps; pos++) {
            const Comp *c = &comps[pos];
            for (int ty = 0; ty < 3; ty++) {
                long long n = c->n_out[ty] + c->n_in[ty];
                if (n)
                    memcpy((char *)c->chunk[ty] + (size_t)(row * n) * size[ty], c->vals[ty],
                           (size_t)n * size[ty]);
            }
            apply(c->before, c->n_before);
            for (int step = 0; step < 3; step++) {
                /* step 0: set inputs, 1: doStep, 2: get outputs */
                int nf = step == 1 ? 1 : 3;
                for (int ty = 0; ty < nf; ty++) {
                    int function;
                    fmiStatus st;
                    double t1 = 0.0;
                    if (step == 0) {
                        if (!c->set[ty]) continue;
                        function = F_SET_REAL + ty;
                    } else if (step == 1) {
                        function = F_DO_STEP;
                    } else {
                        if (!c->get[ty]) continue;
                        function = F_GET_REAL + ty;
                    }
                    vk_where[0] = pos;
                    vk_where[1] = function;
                    if (fmu_time) t1 = now();
                    if (step == 0) {
                        void *in = (char *)c->vals[ty] + (size_t)c->n_out[ty] * size[ty];
                        st = ty == 0 ? ((SetRealF)c->set[0])(c->component, c->vr_in[0],
                                                             (size_t)c->n_in[0], in)
                                     : ((SetIntF)c->set[ty])(c->component, c->vr_in[ty],
                                                             (size_t)c->n_in[ty], in);
                    } else if (step == 1) {
                        st = ((DoStepF)c->do_step)(c->component, t, h, 1);
                    } else {
                        st = ty == 0 ? ((GetRealF)c->get[0])(c->component, c->vr_out[0],
                                                             (size_t)c->n_out[0], c->vals[0])
                                     : ((GetIntF)c->get[ty])(c->component, c->vr_out[ty],
                                                             (size_t)c->n_out[ty], c->vals[ty]);
                    }
                    if (fmu_time) *fmu_time += now() - t1;
                    vk_where[0] = vk_where[1] = -1;
                    if (st == 1) {
                        on_warning(k, pos, function);
                    } else if (st != 0) {
                        failure->k = k;
                        failure->position = pos;
                        failure->function = function;
                        failure->status = st;
                        return -1;
                    }
                }
            }
        }
        if (stop_flag && *stop_flag)
            return k + 1;
    }
    return k_end;
}
