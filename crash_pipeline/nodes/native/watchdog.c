/* A process watchdog that needs no interpreter lock: once armed, a detached thread sleeps and
 * then ends the process with the given exit status, unless disarmed first. A node arms it when
 * its work is done and it starts tearing down DDS: a teardown that blocks in C++ while holding
 * the interpreter lock (or during interpreter finalization) cannot be ended from Python, and
 * nothing of value is lost at that point (docs/decisions.md, "A node's end").
 * Built as an extension module of the package and called through ctypes (nodes/watchdog.py). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static atomic_long generation = 0;

/* process groups to SIGKILL before exiting (the node processes a replay started) */
#define MAX_GROUPS 64
static atomic_int groups[MAX_GROUPS];

struct job {
    long generation;
    double seconds;
    int status;
    char line[512];
};

static void *wait_then_exit(void *arg)
{
    struct job *job = arg;
    struct timespec left = {(time_t)job->seconds,
                            (long)((job->seconds - (double)(time_t)job->seconds) * 1e9)};
    while (nanosleep(&left, &left) != 0) {
    }
    if (atomic_load(&generation) == job->generation) {
        size_t n = strlen(job->line);
        for (int i = 0; i < MAX_GROUPS; i++) {
            int g = atomic_load(&groups[i]);
            if (g > 0)
                kill(-g, SIGKILL);
        }
        if (n > 0 && write(2, job->line, n) < 0) {
        }
        _exit(job->status);
    }
    free(job);
    return NULL;
}

/* Arm: after `seconds`, write `line` (may be empty) to stderr and _exit(status). 0 if armed. */
int watchdog_arm(double seconds, int status, const char *line)
{
    pthread_t thread;
    pthread_attr_t attr;
    struct job *job = calloc(1, sizeof *job);
    int rc;
    if (job == NULL || !(seconds >= 0.0))
        return -1;
    job->generation = atomic_fetch_add(&generation, 1) + 1;
    job->seconds = seconds;
    job->status = status;
    strncpy(job->line, line ? line : "", sizeof job->line - 1);
    pthread_attr_init(&attr);
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    rc = pthread_create(&thread, &attr, wait_then_exit, job);
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        free(job);
        return -1;
    }
    return 0;
}

/* Disarm every armed watchdog (their threads wake and return). */
void watchdog_disarm(void) { atomic_fetch_add(&generation, 1); }

/* Also SIGKILL process group `pgid` when a watchdog fires (0 if registered, -1: full). */
int watchdog_add_group(int pgid)
{
    for (int i = 0; i < MAX_GROUPS; i++) {
        int expected = 0;
        if (atomic_compare_exchange_strong(&groups[i], &expected, pgid))
            return 0;
    }
    return -1;
}

/* Forget process group `pgid`. */
void watchdog_remove_group(int pgid)
{
    for (int i = 0; i < MAX_GROUPS; i++) {
        int expected = pgid;
        atomic_compare_exchange_strong(&groups[i], &expected, 0);
    }
}

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_watchdog",
                                    "a process watchdog without the interpreter lock "
                                    "(called through ctypes)",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__watchdog(void) { return PyModule_Create(&module); }
