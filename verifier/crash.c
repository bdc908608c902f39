/* Crash report for FMU code: a handler for SIGSEGV, SIGBUS, SIGABRT, SIGFPE and SIGILL that
 * names the component whose FMU crashed and the FMI function it was in, renames the log's
 * partial file into place (what ran stays readable) and exits with code 2.
 *
 * It needs no breadcrumb from the caller, so it works whatever runs the FMI calls (the
 * Python loop, a compiled kernel, initialization): the stack of the crashing thread is walked
 * (backtrace) and each frame's shared object looked up (dladdr); the first group of frames
 * inside a registered FMU library is the FMU, and the outermost of them is the FMI entry
 * point the master called (with -fvisibility=hidden an FMU exports only its fmi2* functions,
 * and a return address inside fmi2DoStep's body has fmi2DoStep as its nearest symbol).
 *
 * Only async-signal-safe calls are made besides backtrace and dladdr, which crash reporters
 * commonly use in handlers; backtrace is called once at install time so that its lazy loading
 * of the unwinder does not happen inside the handler.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <execinfo.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#if defined(_WIN32)
#define VC_EXPORT __declspec(dllexport)
#else
#define VC_EXPORT __attribute__((visibility("default")))
#endif

#define MAX_SLOTS 64
#define NAME_CAP 256
#define PATH_CAP 4096

static char names[MAX_SLOTS][NAME_CAP];
static char prefixes[MAX_SLOTS][PATH_CAP];
static int used[MAX_SLOTS];
static char log_partial[PATH_CAP], log_final[PATH_CAP];
static int have_log;
static int installed;
static const int signals[] = {SIGSEGV, SIGBUS, SIGABRT, SIGFPE, SIGILL};
#define N_SIGNALS ((int)(sizeof signals / sizeof signals[0]))
static struct sigaction previous[N_SIGNALS];
static char alt_stack[1 << 16];

static void put(const char *s)
{
    size_t n = strlen(s);
    while (n > 0) {
        ssize_t w = write(2, s, n);
        if (w <= 0) return;
        s += w;
        n -= (size_t)w;
    }
}

static const char *signal_name(int sig)
{
    switch (sig) {
    case SIGSEGV: return "SIGSEGV (invalid memory access)";
    case SIGBUS: return "SIGBUS (bus error, e.g. a truncated or changed library file)";
    case SIGABRT: return "SIGABRT (abort)";
    case SIGFPE: return "SIGFPE (arithmetic fault)";
    case SIGILL: return "SIGILL (illegal instruction)";
    default: return "a fatal signal";
    }
}

static int slot_of(const char *file)
{
    int i;
    for (i = 0; i < MAX_SLOTS; i++)
        if (used[i] && strncmp(file, prefixes[i], strlen(prefixes[i])) == 0) return i;
    return -1;
}

static void handler(int sig, siginfo_t *info, void *context)
{
    void *frames[128];
    int n, i, slot = -1;
    const char *function = NULL, *file = NULL;
    (void)info;
    (void)context;
    n = backtrace(frames, 128);
    for (i = 0; i < n; i++) {
        Dl_info d;
        int s = -1;
        if (dladdr(frames[i], &d) && d.dli_fname) s = slot_of(d.dli_fname);
        if (s >= 0 && (slot < 0 || s == slot)) {
            slot = s;
            function = d.dli_sname;
            file = d.dli_fname;
        } else if (slot >= 0) {
            break;   /* left the FMU: the last frame inside it was the entry point */
        }
    }
    if (slot >= 0) {
        const char *base = strrchr(file, '/');
        put("error: component '");
        put(names[slot]);
        put("': its FMU (");
        put(base ? base + 1 : file);
        put(") crashed with ");
        put(signal_name(sig));
        put(" in ");
        put(function ? function : "an FMI call");
        put("; the run was stopped");
    } else {
        put("error: the tool crashed with ");
        put(signal_name(sig));
        put(" outside the FMUs' code");
    }
    if (have_log && rename(log_partial, log_final) == 0) {
        put("; the log of what ran is ");
        put(log_final);
    }
    put("\n");
    _exit(2);
}

VC_EXPORT int vc_install(void)
{
    struct sigaction sa;
    stack_t ss;
    void *warm[4];
    int i;
    if (installed) return 0;
    backtrace(warm, 4);
    ss.ss_sp = alt_stack;
    ss.ss_size = sizeof alt_stack;
    ss.ss_flags = 0;
    sigaltstack(&ss, NULL);   /* a stack overflow in an FMU still gets its report */
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = handler;
    sa.sa_flags = SA_SIGINFO | SA_ONSTACK | SA_RESETHAND;
    sigemptyset(&sa.sa_mask);
    for (i = 0; i < N_SIGNALS; i++)
        if (sigaction(signals[i], &sa, &previous[i]) != 0) return -1;
    installed = 1;
    return 0;
}

VC_EXPORT void vc_uninstall(void)
{
    int i;
    if (!installed) return;
    for (i = 0; i < N_SIGNALS; i++) sigaction(signals[i], &previous[i], NULL);
    installed = 0;
}

/* Register the component ``name`` whose FMU library lies under ``prefix``; -1 when full. */
VC_EXPORT int vc_register(const char *name, const char *prefix)
{
    int i;
    for (i = 0; i < MAX_SLOTS; i++) {
        if (!used[i]) {
            snprintf(names[i], NAME_CAP, "%s", name);
            snprintf(prefixes[i], PATH_CAP, "%s", prefix);
            used[i] = 1;
            return i;
        }
    }
    return -1;
}

VC_EXPORT int vc_unregister(int slot)
{
    int i, left = 0;
    if (slot >= 0 && slot < MAX_SLOTS) used[slot] = 0;
    for (i = 0; i < MAX_SLOTS; i++) left += used[i];
    return left;
}

VC_EXPORT void vc_set_log(const char *partial, const char *final_path)
{
    if (partial && final_path) {
        snprintf(log_partial, PATH_CAP, "%s", partial);
        snprintf(log_final, PATH_CAP, "%s", final_path);
        have_log = 1;
    } else {
        have_log = 0;
    }
}
