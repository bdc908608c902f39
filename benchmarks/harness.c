/* The limit for the master's loop: a C program making the FMU calls the master makes, in the
 * same order, and nothing else (no log, no Python). Benchmark only (bench_master.py).
 *
 * It reads the plan the master prepared for a run (written by bench_master.py: libraries,
 * value references, parameter values, initialization sequence, routes, stop output), runs
 * instantiation and initialization like the master, then times the step loop with the
 * process CPU clock:  start routes; per component: before routes, fmi2Set{Real,Integer,
 * Boolean}, fmi2DoStep, fmi2Get{Real,Integer,Boolean}; stop output. It prints one JSON line:
 * loop CPU seconds, steps run, and the final Real outputs (to check it ran the same loop).
 *
 *   cc -O2 -o harness harness.c -ldl && ./harness plan.txt
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef int St;
typedef void *(*InstF)(const char *, int, const char *, const char *, const void *, int, int);
typedef St (*SetupF)(void *, int, double, double, int, double);
typedef St (*ModeF)(void *);
typedef St (*SetRF)(void *, const unsigned *, size_t, const double *);
typedef St (*SetIF)(void *, const unsigned *, size_t, const int *);
typedef St (*GetRF)(void *, const unsigned *, size_t, double *);
typedef St (*GetIF)(void *, const unsigned *, size_t, int *);
typedef St (*StepF)(void *, double, double, int);

typedef struct { void (*logger)(void *, const char *, St, const char *, const char *, ...);
                 void *(*alloc)(size_t, size_t); void (*free)(void *);
                 void *step_finished; void *env; } Callbacks;

static void logger(void *env, const char *name, St st, const char *cat, const char *msg, ...)
{
    (void)env; (void)name; (void)st; (void)cat; (void)msg;
}

typedef struct {
    void *c;
    SetRF setR; SetIF setI, setB; GetRF getR; GetIF getI, getB; StepF step;
    ModeF enter, exit_;
    SetupF setup;
    int n_out[3], n_in[3];
    unsigned *vr_out[3], *vr_in[3];
    double *r; int *iv[2];   /* value buffers: Real; Integer, Boolean: [outputs..., inputs...] */
    int n_before; int *before;   /* route ids */
} Comp;

typedef struct { int type, dc, di, sc, si, tf; double f, o; } Route;

static Comp *comps; static int nc;
static Route *routes; static int nr;

static void *slot(int type, int c, int i)
{
    if (type == 0) return &comps[c].r[i];
    return &comps[c].iv[type - 1][i];
}

static void apply(const Route *r)
{
    if (r->type == 0) {
        double x = *(double *)slot(0, r->sc, r->si);
        if (r->tf) { x = x * r->f; x = x + r->o; }
        *(double *)slot(0, r->dc, r->di) = x;
    } else {
        *(int *)slot(r->type, r->dc, r->di) = *(int *)slot(r->type, r->sc, r->si);
    }
}

static double cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

#define CHECK(x) do { St s_ = (x); if (s_ > 1) { fprintf(stderr, "status %d at %s:%d\n", s_, \
    __FILE__, __LINE__); exit(1); } } while (0)

int main(int argc, char **argv)
{
    if (argc != 2) { fprintf(stderr, "usage: harness plan.txt\n"); return 2; }
    FILE *f = fopen(argv[1], "r");
    if (!f) { perror(argv[1]); return 2; }
    double t0, h; long long n; int stop_c, stop_i;
    if (fscanf(f, "%lf %lf %lld %d %d %d", &t0, &h, &n, &stop_c, &stop_i, &nc) != 6) return 3;
    comps = calloc(nc, sizeof(Comp));
    static Callbacks cb;
    cb.logger = logger; cb.alloc = calloc; cb.free = free;
    for (int c = 0; c < nc; c++) {
        Comp *m = &comps[c];
        char lib[4096], name[256], guid[256], uri[4096];
        if (fscanf(f, "%4095s %255s %255s %4095s", lib, name, guid, uri) != 4) return 3;
        void *dl = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
        if (!dl) { fprintf(stderr, "%s\n", dlerror()); return 3; }
        InstF inst = (InstF)dlsym(dl, "fmi2Instantiate");
        m->setup = (SetupF)dlsym(dl, "fmi2SetupExperiment");
        m->enter = (ModeF)dlsym(dl, "fmi2EnterInitializationMode");
        m->exit_ = (ModeF)dlsym(dl, "fmi2ExitInitializationMode");
        m->setR = (SetRF)dlsym(dl, "fmi2SetReal"); m->getR = (GetRF)dlsym(dl, "fmi2GetReal");
        m->setI = (SetIF)dlsym(dl, "fmi2SetInteger"); m->getI = (GetIF)dlsym(dl, "fmi2GetInteger");
        m->setB = (SetIF)dlsym(dl, "fmi2SetBoolean"); m->getB = (GetIF)dlsym(dl, "fmi2GetBoolean");
        m->step = (StepF)dlsym(dl, "fmi2DoStep");
        m->c = inst(name, 1, guid, uri, &cb, 0, 0);
        if (!m->c) { fprintf(stderr, "instantiate %s failed\n", name); return 3; }
        for (int t = 0; t < 3; t++) {
            if (fscanf(f, "%d %d", &m->n_out[t], &m->n_in[t]) != 2) return 3;
            m->vr_out[t] = calloc(m->n_out[t] + 1, sizeof(unsigned));
            m->vr_in[t] = calloc(m->n_in[t] + 1, sizeof(unsigned));
            for (int i = 0; i < m->n_out[t]; i++) if (fscanf(f, "%u", &m->vr_out[t][i]) != 1) return 3;
            for (int i = 0; i < m->n_in[t]; i++) if (fscanf(f, "%u", &m->vr_in[t][i]) != 1) return 3;
        }
        m->r = calloc(m->n_out[0] + m->n_in[0] + 1, sizeof(double));
        m->iv[0] = calloc(m->n_out[1] + m->n_in[1] + 1, sizeof(int));
        m->iv[1] = calloc(m->n_out[2] + m->n_in[2] + 1, sizeof(int));
        CHECK(m->setup(m->c, 0, 0.0, t0, 1, t0 + n * h));
        int np;
        if (fscanf(f, "%d", &np) != 1) return 3;
        for (int p = 0; p < np; p++) {
            int type; unsigned vr; double v;
            if (fscanf(f, "%d %u %lf", &type, &vr, &v) != 3) return 3;
            if (type == 0) CHECK(m->setR(m->c, &vr, 1, &v));
            else { int iv = (int)v; CHECK((type == 1 ? m->setI : m->setB)(m->c, &vr, 1, &iv)); }
        }
    }
    if (fscanf(f, "%d", &nr) != 1) return 3;
    routes = calloc(nr + 1, sizeof(Route));
    int n_start = 0; int *start = calloc(nr + 1, sizeof(int));
    for (int c = 0; c < nc; c++) comps[c].before = calloc(nr + 1, sizeof(int));
    for (int i = 0; i < nr; i++) {
        Route *r = &routes[i]; int at_start;
        if (fscanf(f, "%d %d %d %d %d %d %d %lf %lf", &at_start, &r->type, &r->dc, &r->di,
                   &r->sc, &r->si, &r->tf, &r->f, &r->o) != 9) return 3;
        if (at_start) start[n_start++] = i;
        else comps[r->dc].before[comps[r->dc].n_before++] = i;
    }
    for (int c = 0; c < nc; c++) CHECK(comps[c].enter(comps[c].c));
    int ni;
    if (fscanf(f, "%d", &ni) != 1) return 3;
    for (int s = 0; s < ni; s++) {
        /* output: 0 comp type vr idx | input: 1 route-id type vr idx */
        int kind, a, type, idx; unsigned vr;
        if (fscanf(f, "%d %d %d %u %d", &kind, &a, &type, &vr, &idx) != 5) return 3;
        if (kind == 0) {
            Comp *m = &comps[a];
            if (type == 0) CHECK(m->getR(m->c, &vr, 1, &m->r[idx]));
            else CHECK((type == 1 ? m->getI : m->getB)(m->c, &vr, 1, &m->iv[type - 1][idx]));
        } else {
            Route *r = &routes[a]; Comp *m = &comps[r->dc];
            apply(r);
            if (type == 0) CHECK(m->setR(m->c, &vr, 1, &m->r[idx]));
            else CHECK((type == 1 ? m->setI : m->setB)(m->c, &vr, 1, &m->iv[type - 1][idx]));
        }
    }
    for (int c = 0; c < nc; c++) CHECK(comps[c].exit_(comps[c].c));
    for (int c = 0; c < nc; c++) {
        Comp *m = &comps[c];
        if (m->n_out[0]) CHECK(m->getR(m->c, m->vr_out[0], m->n_out[0], m->r));
        if (m->n_out[1]) CHECK(m->getI(m->c, m->vr_out[1], m->n_out[1], m->iv[0]));
        if (m->n_out[2]) CHECK(m->getB(m->c, m->vr_out[2], m->n_out[2], m->iv[1]));
    }
    for (int c = 0; c < nc; c++)
        for (int i = 0; i < comps[c].n_before; i++) apply(&routes[comps[c].before[i]]);

    long long k;
    double c0 = cpu();
    for (k = 0; k < n; k++) {
        double t = t0 + (double)k * h;
        for (int i = 0; i < n_start; i++) apply(&routes[start[i]]);
        for (int c = 0; c < nc; c++) {
            Comp *m = &comps[c];
            for (int i = 0; i < m->n_before; i++) apply(&routes[m->before[i]]);
            if (m->n_in[0]) CHECK(m->setR(m->c, m->vr_in[0], m->n_in[0], m->r + m->n_out[0]));
            if (m->n_in[1]) CHECK(m->setI(m->c, m->vr_in[1], m->n_in[1], m->iv[0] + m->n_out[1]));
            if (m->n_in[2]) CHECK(m->setB(m->c, m->vr_in[2], m->n_in[2], m->iv[1] + m->n_out[2]));
            CHECK(m->step(m->c, t, h, 1));
            if (m->n_out[0]) CHECK(m->getR(m->c, m->vr_out[0], m->n_out[0], m->r));
            if (m->n_out[1]) CHECK(m->getI(m->c, m->vr_out[1], m->n_out[1], m->iv[0]));
            if (m->n_out[2]) CHECK(m->getB(m->c, m->vr_out[2], m->n_out[2], m->iv[1]));
        }
        if (stop_c >= 0 && comps[stop_c].iv[1][stop_i]) { k++; break; }
    }
    double loop = cpu() - c0;
    printf("{\"loop_cpu\": %.9f, \"steps\": %lld, \"final\": [", loop, k);
    int first = 1;
    for (int c = 0; c < nc; c++)
        for (int i = 0; i < comps[c].n_out[0]; i++, first = 0)
            printf("%s%.17g", first ? "" : ", ", comps[c].r[i]);
    printf("]}\n");
    return 0;
}
