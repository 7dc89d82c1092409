/* A fuzzer of FMI 2.0 co-simulation calls for one FMU binary: random call sequences and values, many cases
 * in one process, each case drawn from its own seed so that any case runs again alone.
 *
 *   fuzz [--first K] [--cases N] [--seed S] [--steps MAX] BINARY GUID RESOURCES SPEC...
 *
 * SPEC names the FMU's variables: KIND:VR or KIND:VR=START, KIND one of rp ri ro (Real parameter, input,
 * output), ip ib (Integer parameter; ib: one whose value sets the work of initialization, such as a number
 * of samples, drawn at most BUDGET), bp bo (Boolean parameter, output), sp (String parameter). The START of
 * an input is a value the component runs on; a parameter's is its start value.
 *
 * A case is one of two kinds. An accepted case (every sixth: K % 6 == 0) is a valid life cycle (the start
 * values set, inputs held, steps, FMU states saved, serialized, restored and stepped again to the same bits,
 * Reset and again): every call must return fmi2OK. A hostile case draws calls at random, out of order too,
 * with wrong value references, wrong counts (within the arrays, which are allocated to their count so that
 * AddressSanitizer sees a read or write beyond them), NaN, infinities, huge, negative and zero values, wrong
 * steps and times, garbage and truncated FMU states, bad GUIDs and resource URIs, NULL where FMI allows it.
 * Until a call returns fmi2Error any call may follow; after fmi2Error only what FMI 2.0 allows then
 * (fmi2Reset, fmi2FreeInstance, fmi2SetFMUstate of a state saved before, the getters, the FMU state
 * functions, fmi2SetDebugLogging), and after fmi2Fatal only fmi2FreeInstance.
 *
 * Checked on every call: the status is an fmi2Status (fmi2OK .. fmi2Fatal); a status other than fmi2OK (and
 * fmi2Instantiate's NULL) comes with a message through the logger that names its reason, under the
 * instance's name and the host's environment; a call that returns fmi2OK logs no error; an accepted case
 * sees fmi2OK only. A failure prints the case (seed and number) and the calls of the case, and exits 1; a
 * crash or a sanitizer's report (with abort_on_error=1) prints the case before the process dies. Exit 0
 * after "N cases: A accepted, H hostile, C calls (...)".
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2FunctionTypes.h"

#if defined(__SANITIZE_ADDRESS__)
int __lsan_do_recoverable_leak_check(void);
#endif

#define MAX_VARIABLES 4096
#define MAX_STATES 4
#define TRACE_CAPACITY (1 << 16)
#define MESSAGE_CAPACITY 8192
#define BUDGET 64                 /* the most an "ib" Integer parameter is drawn: the work of initialization */
#define CASE_SECONDS 20           /* a case that takes longer is a failure (a hang) */

/* -- the FMU ------------------------------------------------------------------------------------------- */

typedef enum { REAL, INTEGER, BOOLEAN, STRING } Kind;
typedef enum { PARAMETER, INPUT, OUTPUT } Role;

typedef struct {
    Kind kind;
    Role role;
    int costly;
    fmi2ValueReference vr;
    double start;                 /* Real, Integer, Boolean */
    const char *text;             /* String */
    int has_start;
} Variable;

static Variable variables[MAX_VARIABLES];
static size_t n_variables;
static fmi2ValueReference max_vr;

static struct {
    fmi2GetTypesPlatformTYPE *types_platform;
    fmi2GetVersionTYPE *version;
    fmi2SetDebugLoggingTYPE *debug_logging;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2GetStringTYPE *get_string;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2SetStringTYPE *set_string;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *serialized_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    fmi2GetDirectionalDerivativeTYPE *directional;
    fmi2SetRealInputDerivativesTYPE *input_derivatives;
    fmi2GetRealOutputDerivativesTYPE *output_derivatives;
    fmi2DoStepTYPE *do_step;
    fmi2CancelStepTYPE *cancel_step;
    fmi2GetStatusTYPE *status;
    fmi2GetRealStatusTYPE *real_status;
    fmi2GetIntegerStatusTYPE *integer_status;
    fmi2GetBooleanStatusTYPE *boolean_status;
    fmi2GetStringStatusTYPE *string_status;
} f;

static const char *guid, *resources, *binary;

/* -- the case: its id, its calls, and how a failure is reported ------------------------------------------ */

static unsigned long long seed = 1;
static long case_number = -1;
static char trace[TRACE_CAPACITY];
static size_t traced;
static char reproduce[4096];
static char case_line[256];            /* written by signal handlers: prepared before the case runs */

static void note(const char *format, ...)
{
    va_list args;
    if (traced + 2 >= sizeof trace)
        return;
    va_start(args, format);
    int used = vsnprintf(trace + traced, sizeof trace - traced, format, args);
    va_end(args);
    traced = used < 0 ? traced : traced + (size_t)used >= sizeof trace ? sizeof trace - 1 : traced + (size_t)used;
}

static void fail(const char *format, ...)
{
    va_list args;
    fprintf(stderr, "FUZZ FAILURE in case %ld (seed %llu) of %s: ", case_number, seed, binary);
    va_start(args, format);
    vfprintf(stderr, format, args);
    va_end(args);
    fprintf(stderr, "\nreproduce: %s --first %ld --cases 1\ncalls of the case:\n%s\n", reproduce, case_number, trace);
    exit(1);
}

/* async-signal-safe: the case's line was prepared before the case began */
static void died(int signal_number)
{
    ssize_t written = write(STDERR_FILENO, case_line, strlen(case_line));
    (void)written;
    if (signal_number == SIGALRM) {
        static const char hang[] = "the case did not finish in time (a hang)\n";
        written = write(STDERR_FILENO, hang, sizeof hang - 1);
        _exit(3);
    }
    signal(signal_number, SIG_DFL);
    raise(signal_number);
}

/* -- the logger: what each call logged --------------------------------------------------------------- */

static struct {
    int count, problems;          /* messages, and of them with a status other than fmi2OK */
    int reasoned;                 /* of those, naming a reason */
    int errors;                   /* with fmi2Error or fmi2Fatal */
    char last[MESSAGE_CAPACITY];
    const char *name;             /* the instance's name as instantiated */
    fmi2ComponentEnvironment environment;
} logged;

/* whether a message names a reason: what was refused or failed, then ": " and why */
static int names_reason(const char *text)
{
    const char *colon = strrchr(text, ':');
    int refusal = strstr(text, "refused") || strstr(text, "failed") || strstr(text, "could not") ||
                  strstr(text, "not ") || strstr(text, "cannot");
    return refusal && colon && strlen(colon) > 3;
}

static int environment_cookie;        /* &environment_cookie: the componentEnvironment a case may pass */

static void logger(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list args;
    char text[MESSAGE_CAPACITY];
    if (!message)
        fail("the logger was called with no message (NULL)");
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    note("    logged [%d %s] %.300s\n", (int)status, category ? category : "(NULL)", text);
    if ((int)status < fmi2OK || (int)status > fmi2Fatal)
        fail("the logger was called with status %d, not an fmi2Status", (int)status);
    if (!category || !instance)
        fail("the logger was called with no category or instance name (NULL)");
    if (environment != logged.environment)
        fail("the logger was called with another componentEnvironment than the host gave");
    if (logged.name && strcmp(instance, logged.name) != 0)
        fail("the logger was called with instance name '%.100s' (%zu bytes), not '%.100s' (%zu bytes)", instance,
             strlen(instance), logged.name, strlen(logged.name));
    logged.count++;
    logged.problems += status != fmi2OK;
    logged.reasoned += status != fmi2OK && names_reason(text);
    logged.errors += status == fmi2Error || status == fmi2Fatal;
    snprintf(logged.last, sizeof logged.last, "%s", text);
}

static void step_finished(fmi2ComponentEnvironment environment, fmi2Status status)
{
    (void)environment, (void)status;
    fail("stepFinished was called: doStep never runs asynchronously here");
}

/* -- the random draws --------------------------------------------------------------------------------- */

static uint64_t rng;

static uint64_t next(void)                 /* splitmix64 */
{
    uint64_t z = (rng += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static unsigned below(unsigned n)          /* 0 .. n - 1 */
{
    return n ? (unsigned)(next() % n) : 0;
}

static int chance(double p)
{
    return (double)(next() >> 11) / 9007199254740992.0 < p;
}

static double uniform(double low, double high)
{
    return low + (high - low) * ((double)(next() >> 11) / 9007199254740992.0);
}

static double hostile_real(double start)
{
    static const double SPECIAL[] = {0.0, -0.0, 1.0, -1.0, 1e300, -1e300, DBL_MAX, -DBL_MAX, DBL_MIN, 5e-324,
                                     -5e-324, 1e-300, 1e10, -1e10, 0.5, 2.0};
    switch (below(8)) {
    case 0: return NAN;
    case 1: return chance(0.5) ? INFINITY : -INFINITY;
    case 2: case 3: return SPECIAL[below(sizeof SPECIAL / sizeof *SPECIAL)];
    case 4: return start;
    case 5: return start * uniform(0.5, 1.5) + uniform(-0.1, 0.1);
    case 6: return -start;
    default: return uniform(-10.0, 10.0);
    }
}

static int hostile_integer(const Variable *v)
{
    static const int SPECIAL[] = {INT_MIN, INT_MIN + 1, -1000, -2, -1, 0, 1, 2, 3, 8, 9, 1000, INT_MAX - 1, INT_MAX};
    int value;
    switch (below(4)) {
    case 0: value = (int)v->start; break;
    case 1: value = (int)v->start + (int)below(5) - 2; break;
    case 2: value = (int)below(14) - 3; break;
    default: value = SPECIAL[below(sizeof SPECIAL / sizeof *SPECIAL)];
    }
    return v->costly && value > BUDGET ? BUDGET : value;
}

/* -- the host's view of an instance ----------------------------------------------------------------- */

/* FMI 2.0's co-simulation states, as the host follows them */
typedef enum { NONE, INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR, FATAL } Fsm;
static const char *const FSM_NAMES[] = {"none", "instantiated", "initialization mode", "step complete", "step failed",
                                        "terminated", "error", "fatal"};

typedef struct {
    fmi2FMUstate pointer;
    Fsm fsm;                      /* where it was saved; ERROR: saved after an error, no way back */
} Saved;

typedef struct {
    fmi2Component c;
    Fsm fsm;
    double time;                  /* where the next doStep begins */
    Saved saved[MAX_STATES];
    char name[4096];
    int accepted;                 /* every call must return fmi2OK */
    long calls;
} Session;

static long total_calls, statuses[5], initialized, stepped;    /* hostile cases' exits and steps, fmi2OK */

/* the status a call returned, checked: a valid status, and what it must have logged */
static fmi2Status checked(Session *s, const char *call, fmi2Status status)
{
    s->calls++, total_calls++;
    note("  -> %d\n", (int)status);
    if ((int)status < fmi2OK || (int)status > fmi2Fatal)
        fail("%s returned %d, not an fmi2Status of a synchronous doStep (fmi2OK .. fmi2Fatal)", call, (int)status);
    statuses[status]++;
    if (status != fmi2OK && logged.problems == 0)
        fail("%s returned %d with no message through the logger", call, (int)status);
    if (status != fmi2OK && !logged.reasoned)
        fail("%s returned %d, and no message names a reason: '%s'", call, (int)status, logged.last);
    if (status == fmi2OK && logged.errors)
        fail("%s returned fmi2OK but logged an error: '%s'", call, logged.last);
    if (s->accepted && status != fmi2OK)
        fail("%s returned %d in a valid life cycle (in state %s): '%s'", call, (int)status, FSM_NAMES[s->fsm],
             logged.last);
    if (status == fmi2Error)
        s->fsm = ERROR;
    else if (status == fmi2Fatal)
        s->fsm = FATAL;
    return status;
}

static void begin(const char *format, ...)
{
    va_list args;
    logged.count = logged.problems = logged.reasoned = logged.errors = 0;
    logged.last[0] = '\0';
    va_start(args, format);
    if (traced + 2 < sizeof trace) {
        int used = vsnprintf(trace + traced, sizeof trace - traced, format, args);
        traced = used < 0 ? traced : traced + (size_t)used >= sizeof trace ? sizeof trace - 1 : traced + (size_t)used;
    }
    va_end(args);
}

/* -- instances ------------------------------------------------------------------------------------------ */

static int instantiate(Session *s, int valid)
{
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const char *id = guid, *where = resources;
    char wrong[128];
    fmi2Type type = fmi2CoSimulation;
    fmi2Boolean visible = fmi2False, logging = valid ? (fmi2Boolean)chance(0.5) : (fmi2Boolean)below(3);
    snprintf(s->name, sizeof s->name, "fuzz");
    if (!valid) {
        switch (below(12)) {
        case 0: id = NULL; break;
        case 1: id = ""; break;
        case 2: snprintf(wrong, sizeof wrong, "%s", guid), wrong[0] = wrong[0] == '0' ? '1' : '0', id = wrong; break;
        case 3: snprintf(wrong, sizeof wrong, "%s}", guid), id = wrong; break;
        case 4: type = fmi2ModelExchange; break;
        default: break;
        }
        static const char *const WHERE[] = {NULL, "", "file:///nonexistent/resources", "%s%n%%", "http://[::1"};
        if (chance(0.3))
            where = WHERE[below(5)];
        switch (below(6)) {
        case 0: snprintf(s->name, sizeof s->name, "%%s%%n%%d'\"\\ %%"); break;
        case 1: memset(s->name, 'n', 3000), s->name[3000] = '\0'; break;
        case 2: snprintf(s->name, sizeof s->name, "instance\n\t\x7f"); break;
        default: break;
        }
        if (chance(0.5))
            callbacks.allocateMemory = NULL, callbacks.freeMemory = NULL;   /* canNotUseMemoryManagementFunctions */
        if (chance(0.5))
            callbacks.componentEnvironment = &environment_cookie;
        if (chance(0.2))
            callbacks.stepFinished = step_finished;
        visible = (fmi2Boolean)below(2);
    }
    logged.name = s->name;
    logged.environment = callbacks.componentEnvironment;
    begin("fmi2Instantiate(%.40s, %d, %s, %s, logger, %d, %d)\n", s->name, (int)type, id ? id : "NULL",
          where ? where : "NULL", (int)visible, (int)logging);
    s->c = f.instantiate(s->name, type, id, where, &callbacks, visible, logging);
    memset(&callbacks, 0, sizeof callbacks);      /* the FMU must have copied them */
    s->calls++, total_calls++;
    note("  -> %s\n", s->c ? "an instance" : "NULL");
    if (!s->c) {
        if (valid)
            fail("fmi2Instantiate refused a valid instantiation: '%s'", logged.last);
        if (!logged.reasoned)
            fail("fmi2Instantiate returned NULL with no message naming a reason ('%s')", logged.last);
        return 0;
    }
    if (id != guid && (!id || strcmp(id, guid) != 0))
        fail("fmi2Instantiate accepted another GUID than the FMU's");
    if (type != fmi2CoSimulation)
        fail("fmi2Instantiate accepted fmi2ModelExchange");
    s->fsm = INSTANTIATED;
    s->time = 0.0;
    return 1;
}

static void free_states(Session *s)
{
    for (int k = 0; k < MAX_STATES; k++)
        if (s->saved[k].pointer) {
            begin("fmi2FreeFMUstate(state %d)\n", k);
            checked(s, "fmi2FreeFMUstate", f.free_state(s->c, &s->saved[k].pointer));
            if (s->saved[k].pointer)
                fail("fmi2FreeFMUstate left the state's pointer set");
        }
}

static void free_instance(Session *s)
{
    if (s->fsm != FATAL)
        free_states(s);
    begin("fmi2FreeInstance\n");
    f.free_instance(s->c);
    s->calls++, total_calls++;
    if (logged.errors)
        fail("fmi2FreeInstance logged an error: '%s'", logged.last);
    for (int k = 0; k < MAX_STATES; k++)   /* after fmi2Fatal: the host may no longer call fmi2FreeFMUstate */
        s->saved[k].pointer = NULL;
    s->c = NULL;
    s->fsm = NONE;
}

/* -- value references and arrays ------------------------------------------------------------------------- */

static const Variable *of_kind(Kind kind, int settable)
{
    size_t count = 0;
    const Variable *chosen = NULL;
    for (size_t i = 0; i < n_variables; i++)       /* reservoir: one at random among those of the kind */
        if (variables[i].kind == kind && (!settable || variables[i].role != OUTPUT) && below((unsigned)++count) == 0)
            chosen = &variables[i];
    return chosen;
}

/* a value reference for a call on `kind`: mostly one of that kind, else another kind's or none at all */
static fmi2ValueReference draw_vr(Kind kind, const Variable **variable)
{
    const Variable *v = NULL;
    unsigned draw = below(20);
    *variable = NULL;
    if (draw < 15 && (v = of_kind(kind, draw < 8)))
        return (*variable = v)->vr;
    if (draw < 18 && (v = &variables[below((unsigned)n_variables)]))
        return (*variable = v->kind == kind ? v : NULL, v->vr);
    static const fmi2ValueReference WRONG[] = {UINT_MAX, UINT_MAX - 1, 0x80000000u, 1000000};
    return draw == 18 ? max_vr + 1 + below(4) : WRONG[below(4)];
}

/* an array of n elements of `size` bytes, allocated to exactly its count (AddressSanitizer sees beyond it) */
static void *array(size_t n, size_t size)
{
    void *p = malloc(n ? n * size : 1);
    if (!p) {
        fprintf(stderr, "out of memory\n");
        exit(2);
    }
    memset(p, 0xa5, n ? n * size : 1);
    return p;
}

static size_t draw_count(void)
{
    return chance(0.1) ? 0 : chance(0.6) ? 1 + below(3) : below(2 * (unsigned)n_variables + 2);
}

static int lacks_arrays(size_t n)                /* sometimes an array is missing (NULL) though n > 0 */
{
    return n > 0 && chance(0.04);
}

/* -- the calls ------------------------------------------------------------------------------------------- */

static void setup_experiment(Session *s, int valid)
{
    static const double TIMES[] = {0.0, 1.0, -1.0, 1e300, -1e300, NAN, INFINITY, -INFINITY, 5e-324, 0.25};
    fmi2Boolean tolerance_defined = (fmi2Boolean)below(2), stop_defined = (fmi2Boolean)below(2);
    double tolerance = valid ? 1e-6 : hostile_real(1e-6), start = valid ? 0.0 : TIMES[below(10)];
    double stop = valid ? 10.0 : chance(0.5) ? start - 1.0 : hostile_real(10.0);
    begin("fmi2SetupExperiment(%d, %g, %g, %d, %g)\n", (int)tolerance_defined, tolerance, start, (int)stop_defined,
          stop);
    if (checked(s, "fmi2SetupExperiment", f.setup(s->c, tolerance_defined, tolerance, start, stop_defined, stop))
        == fmi2OK)
        s->time = start;
}

static void set_reals(Session *s, Role only, int valid)
{
    size_t n = valid ? 0 : draw_count(), k = 0;
    fmi2ValueReference *vr;
    fmi2Real *value;
    if (valid)
        for (size_t i = 0; i < n_variables; i++)
            n += variables[i].kind == REAL && variables[i].role == only && variables[i].has_start;
    vr = array(n, sizeof *vr), value = array(n, sizeof *value);
    for (size_t i = 0; valid && i < n_variables; i++)
        if (variables[i].kind == REAL && variables[i].role == only && variables[i].has_start)
            vr[k] = variables[i].vr, value[k++] = variables[i].start;
    for (; k < n; k++) {
        const Variable *v;
        vr[k] = draw_vr(REAL, &v);
        value[k] = v && chance(0.5) ? v->start : hostile_real(v ? v->start : 1.0);
    }
    int missing = !valid && lacks_arrays(n);
    begin("fmi2SetReal(%zu values%s):", n, missing ? ", an array NULL" : "");
    for (k = 0; k < n && k < 12; k++)
        note(" %u=%.17g", vr[k], value[k]);
    note("\n");
    checked(s, "fmi2SetReal", f.set_real(s->c, missing && chance(0.5) ? NULL : vr, n, missing ? NULL : value));
    free(vr), free(value);
}

/* every input at the value it runs on, or now and then one of them hostile: a host feeding a loop */
static void set_inputs(Session *s)
{
    size_t n = 0, k = 0;
    for (size_t i = 0; i < n_variables; i++)
        n += variables[i].kind == REAL && variables[i].role == INPUT;
    fmi2ValueReference *vr = array(n, sizeof *vr);
    fmi2Real *value = array(n, sizeof *value);
    for (size_t i = 0; i < n_variables; i++)
        if (variables[i].kind == REAL && variables[i].role == INPUT)
            vr[k] = variables[i].vr, value[k++] = variables[i].start * (1.0 + uniform(-1e-3, 1e-3));
    if (n && chance(0.2)) {
        k = below((unsigned)n);
        value[k] = hostile_real(value[k]);
    }
    begin("fmi2SetReal(%zu inputs):", n);
    for (k = 0; k < n && k < 12; k++)
        note(" %u=%.17g", vr[k], value[k]);
    note("\n");
    checked(s, "fmi2SetReal", f.set_real(s->c, vr, n, value));
    free(vr), free(value);
}

static void set_ints(Session *s, Kind kind, int valid)
{
    size_t n = valid ? 0 : draw_count(), k = 0;
    fmi2ValueReference *vr;
    int *value;
    if (valid)
        for (size_t i = 0; i < n_variables; i++)
            n += variables[i].kind == kind && variables[i].role == PARAMETER && variables[i].has_start;
    vr = array(n, sizeof *vr), value = array(n, sizeof *value);
    for (size_t i = 0; valid && i < n_variables; i++)
        if (variables[i].kind == kind && variables[i].role == PARAMETER && variables[i].has_start)
            vr[k] = variables[i].vr, value[k++] = (int)variables[i].start;
    for (; k < n; k++) {
        const Variable *v;
        vr[k] = draw_vr(kind, &v);
        if (kind == BOOLEAN)
            value[k] = v && chance(0.5) ? (int)v->start : (int)below(4) - 1;        /* -1 .. 2: not 0 or 1 too */
        else
            value[k] = v ? hostile_integer(v) : (int)below(10);
    }
    int missing = !valid && lacks_arrays(n);
    const char *call = kind == BOOLEAN ? "fmi2SetBoolean" : "fmi2SetInteger";
    begin("%s(%zu values%s):", call, n, missing ? ", an array NULL" : "");
    for (k = 0; k < n && k < 12; k++)
        note(" %u=%d", vr[k], value[k]);
    note("\n");
    const fmi2ValueReference *vrs = missing && chance(0.5) ? NULL : vr;
    const int *values = missing && vrs ? NULL : value;
    checked(s, call, kind == BOOLEAN ? f.set_boolean(s->c, vrs, n, values) : f.set_integer(s->c, vrs, n, values));
    free(vr), free(value);
}

static void set_strings(Session *s, int valid)
{
    static char longer[400];
    static const char *const HOSTILE[] = {"", "?", "%s%n%%", "elastic ", "'\"\\\n\t\x01", "rigid", "elastic", "qp",
                                          "closed_form", "improved_closed_form", NULL, longer};
    size_t n = valid ? 0 : draw_count(), k = 0;
    fmi2ValueReference *vr;
    fmi2String *value;
    memset(longer, 'x', sizeof longer - 1);
    if (valid)
        for (size_t i = 0; i < n_variables; i++)
            n += variables[i].kind == STRING && variables[i].has_start;
    vr = array(n, sizeof *vr), value = array(n, sizeof *value);
    for (size_t i = 0; valid && i < n_variables; i++)
        if (variables[i].kind == STRING && variables[i].has_start)
            vr[k] = variables[i].vr, value[k++] = variables[i].text;
    for (; k < n; k++) {
        const Variable *v;
        vr[k] = draw_vr(STRING, &v);
        value[k] = v && chance(0.4) ? v->text : HOSTILE[below(sizeof HOSTILE / sizeof *HOSTILE)];
    }
    int missing = !valid && lacks_arrays(n);
    begin("fmi2SetString(%zu values%s):", n, missing ? ", an array NULL" : "");
    for (k = 0; k < n && k < 12; k++)
        note(" %u='%.20s'", vr[k], value[k] ? value[k] : "(NULL)");
    note("\n");
    checked(s, "fmi2SetString", f.set_string(s->c, missing && chance(0.5) ? NULL : vr, n, missing ? NULL : value));
    free(vr), free(value);
}

/* a getter of `kind`: `every` reads every variable of the kind; the values read are kept in `out` if given */
static fmi2Status get_values(Session *s, Kind kind, int every, double *out, size_t *n_out)
{
    static const char *const CALLS[] = {"fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString"};
    static const size_t SIZES[] = {sizeof(fmi2Real), sizeof(fmi2Integer), sizeof(fmi2Boolean), sizeof(fmi2String)};
    size_t n = every ? 0 : draw_count();
    if (every)
        for (size_t i = 0; i < n_variables; i++)
            n += variables[i].kind == kind;
    fmi2ValueReference *vr = array(n, sizeof *vr);
    void *value = array(n, SIZES[kind]);
    for (size_t i = 0, k = 0; every && i < n_variables; i++)
        if (variables[i].kind == kind)
            vr[k++] = variables[i].vr;
    for (size_t k = every ? n : 0; k < n; k++) {
        const Variable *v;
        vr[k] = draw_vr(kind, &v);
    }
    int missing = !every && lacks_arrays(n);
    const fmi2ValueReference *vrs = missing && chance(0.5) ? NULL : vr;
    void *values = missing && vrs ? NULL : value;
    begin("%s(%zu values%s)\n", CALLS[kind], n, missing ? ", an array NULL" : "");
    fmi2Status status;
    switch (kind) {
    case REAL: status = f.get_real(s->c, vrs, n, values); break;
    case INTEGER: status = f.get_integer(s->c, vrs, n, values); break;
    case BOOLEAN: status = f.get_boolean(s->c, vrs, n, values); break;
    default: status = f.get_string(s->c, vrs, n, values); break;
    }
    checked(s, CALLS[kind], status);
    if (status == fmi2OK && kind == STRING)
        for (size_t k = 0; k < n; k++)       /* each a string the host can read (AddressSanitizer checks it) */
            if (!((fmi2String *)value)[k] || strlen(((fmi2String *)value)[k]) > 100000)
                fail("fmi2GetString returned no string (NULL) or no terminated one for %u", vr[k]);
    if (status == fmi2OK && kind == BOOLEAN)
        for (size_t k = 0; k < n; k++)
            if (((fmi2Boolean *)value)[k] != fmi2True && ((fmi2Boolean *)value)[k] != fmi2False)
                fail("fmi2GetBoolean returned %d for %u, neither fmi2True nor fmi2False", ((fmi2Boolean *)value)[k],
                     vr[k]);
    if (out && status == fmi2OK)
        for (size_t k = 0; k < n; k++)
            out[k] = kind == REAL ? ((fmi2Real *)value)[k] : kind == STRING ? (double)strlen(((fmi2String *)value)[k])
                                                                             : (double)((int *)value)[k];
    if (n_out)
        *n_out = n;
    free(vr), free(value);
    return status;
}

static const double STEPS[] = {1e-3, 5e-4, 2e-3};

static fmi2Status do_step(Session *s, int valid)
{
    static const double HOSTILE[] = {0.0, -1e-3, NAN, INFINITY, -INFINITY, 1e300, 1e-300, 5e-324, 10.0, -10.0, 0.1};
    double t = s->time, h = valid ? STEPS[0] : chance(0.6) ? STEPS[below(3)] : HOSTILE[below(11)];
    if (!valid && chance(0.15)) {
        static const double WRONG[] = {1.0, -1.0, NAN, INFINITY, 1e300, -1e-3};
        t = below(2) ? WRONG[below(6)] : t + WRONG[below(6)];
    }
    fmi2Boolean no_prior = (fmi2Boolean)below(2);
    begin("fmi2DoStep(%.17g, %.17g, %d)\n", t, h, (int)no_prior);
    fmi2Status status = checked(s, "fmi2DoStep", f.do_step(s->c, t, h, no_prior));
    if (status == fmi2OK)
        s->time = t + h;
    else if (status == fmi2Discard)
        s->fsm = STEP_FAILED;
    return status;
}

static int free_slot(const Session *s)
{
    for (int k = 0; k < MAX_STATES; k++)
        if (!s->saved[k].pointer)
            return k;
    return -1;
}

static int used_slot(const Session *s)
{
    int slots[MAX_STATES], n = 0;
    for (int k = 0; k < MAX_STATES; k++)
        if (s->saved[k].pointer)
            slots[n++] = k;
    return n ? slots[below((unsigned)n)] : -1;
}

static int get_state(Session *s, int slot)
{
    Fsm was = s->fsm;
    if (slot < 0)
        return -1;
    begin("fmi2GetFMUstate(state %d%s)\n", slot, s->saved[slot].pointer ? ", reused" : "");
    if (checked(s, "fmi2GetFMUstate", f.get_state(s->c, &s->saved[slot].pointer)) != fmi2OK)
        return -1;
    if (!s->saved[slot].pointer)
        fail("fmi2GetFMUstate returned fmi2OK and no state");
    s->saved[slot].fsm = was;
    return slot;
}

/* the bytes of a state, serialized (malloc'ed), or NULL */
static fmi2Byte *serialized(Session *s, int slot, size_t *size)
{
    *size = 0;
    begin("fmi2SerializedFMUstateSize(state %d)\n", slot);
    if (checked(s, "fmi2SerializedFMUstateSize", f.serialized_size(s->c, s->saved[slot].pointer, size)) != fmi2OK)
        return NULL;
    if (*size == 0 || *size > (1u << 26))
        fail("fmi2SerializedFMUstateSize gave %zu bytes", *size);
    fmi2Byte *bytes = array(*size, 1);
    begin("fmi2SerializeFMUstate(state %d, %zu bytes)\n", slot, *size);
    if (checked(s, "fmi2SerializeFMUstate", f.serialize(s->c, s->saved[slot].pointer, bytes, *size)) != fmi2OK) {
        free(bytes);
        return NULL;
    }
    return bytes;
}

static fmi2Status set_state(Session *s, int slot)
{
    begin("fmi2SetFMUstate(state %d)\n", slot);
    fmi2Status status = checked(s, "fmi2SetFMUstate", f.set_state(s->c, s->saved[slot].pointer));
    if (status == fmi2OK && s->saved[slot].fsm != ERROR) {
        s->fsm = s->saved[slot].fsm;
        /* the time is the state's: where a host resumes is what it saved; the driver keeps stepping from there,
         * and a wrong time is one of the draws anyway */
    }
    return status;
}

/* the FMU state calls with hostile arguments: garbage, truncated, flipped, NULL */
static void hostile_state_call(Session *s)
{
    int slot = used_slot(s);
    size_t size = 0;
    switch (below(9)) {
    case 0: {                                       /* get into a new slot or reuse one; NULL */
        if (chance(0.15)) {
            begin("fmi2GetFMUstate(NULL)\n");
            checked(s, "fmi2GetFMUstate", f.get_state(s->c, NULL));
        } else
            get_state(s, chance(0.3) && slot >= 0 ? slot : free_slot(s));
        return;
    }
    case 1: {                                       /* set: a state saved, NULL, or garbage bytes */
        unsigned char *garbage = NULL;
        if (s->fsm == ERROR)                        /* FMI: back only to a state saved before the error */
            return;
        if (slot >= 0 && chance(0.6)) {
            set_state(s, slot);
            return;
        }
        if (chance(0.5)) {
            size_t n = 4096 + below(1 << 16);
            garbage = array(n, 1);
            for (size_t i = 0; i < n; i++)
                garbage[i] = (unsigned char)next();
        }
        begin("fmi2SetFMUstate(%s)\n", garbage ? "garbage" : "NULL");
        checked(s, "fmi2SetFMUstate", f.set_state(s->c, garbage));
        free(garbage);
        return;
    }
    case 2: {                                       /* free: NULL, a pointer to NULL, a state */
        fmi2FMUstate none = NULL;
        if (slot >= 0 && chance(0.5)) {
            begin("fmi2FreeFMUstate(state %d)\n", slot);
            checked(s, "fmi2FreeFMUstate", f.free_state(s->c, &s->saved[slot].pointer));
            s->saved[slot].pointer = NULL;
            return;
        }
        begin("fmi2FreeFMUstate(%s)\n", chance(0.5) ? "NULL" : "a pointer to NULL");
        checked(s, "fmi2FreeFMUstate", f.free_state(s->c, chance(0.5) ? NULL : &none));
        return;
    }
    case 3: {                                       /* the size of garbage, NULL size */
        fmi2FMUstate state = slot >= 0 && chance(0.5) ? s->saved[slot].pointer : NULL;
        unsigned char *garbage = state ? NULL : array(4096, 1);
        for (size_t i = 0; garbage && i < 4096; i++)
            garbage[i] = (unsigned char)next();
        begin("fmi2SerializedFMUstateSize(%s, %s)\n", state ? "a state" : "garbage", state ? "NULL" : "a size");
        checked(s, "fmi2SerializedFMUstateSize",
                f.serialized_size(s->c, state ? state : garbage, state ? NULL : &size));
        free(garbage);
        return;
    }
    case 4: {                                       /* serialize into too small a buffer, or none */
        if (slot < 0)
            return;
        size_t n = below(64);
        fmi2Byte *bytes = chance(0.2) ? NULL : array(n, 1);
        begin("fmi2SerializeFMUstate(state %d, %s, %zu)\n", slot, bytes ? "a buffer" : "NULL", n);
        checked(s, "fmi2SerializeFMUstate", f.serialize(s->c, s->saved[slot].pointer, bytes, n));
        free(bytes);
        return;
    }
    default: {                                      /* deserialize what was serialized, spoiled or not */
        fmi2Byte *bytes = slot >= 0 ? serialized(s, slot, &size) : NULL;
        size_t n = size;
        if (!bytes) {
            n = below(1 << 14);
            bytes = array(n, 1);
            for (size_t i = 0; i < n; i++)
                bytes[i] = (fmi2Byte)next();
        }
        const char *how = "as serialized";
        switch (below(7)) {
        case 0: n = below((unsigned)n + 1), how = "truncated"; break;
        case 1:                                      /* a byte of the header flipped */
            if (n)
                bytes[below(n < 96 ? (unsigned)n : 96)] ^= (fmi2Byte)(1 + below(255)), how = "its header flipped";
            break;
        case 2:                                      /* bits flipped anywhere, or in the first values */
            for (int k = 0, near = chance(0.5); k < 8 && n; k++)
                bytes[below(near && n > 1024 ? 1024 : (unsigned)n)] ^= (fmi2Byte)(1 << below(8));
            how = "flipped";
            break;
        case 4:                                      /* words past the header overwritten by hostile doubles */
            for (int k = 0; k < 4 && n >= 136; k++) {
                double word = hostile_real(1.0);
                memcpy(bytes + 128 + 8 * below((unsigned)(n - 128) / 8), &word, sizeof word);
            }
            how = "overwritten";
            break;
        case 3: how = "with a size one more"; n += 1; {
                fmi2Byte *longer = array(n, 1);
                memcpy(longer, bytes, n - 1), free(bytes), bytes = longer;
            }
            break;
        default: break;
        }
        int target = chance(0.3) && slot >= 0 ? slot : free_slot(s);
        fmi2FMUstate fresh = NULL, *into = target >= 0 ? &s->saved[target].pointer : &fresh;
        Fsm fsm_of = slot >= 0 ? s->saved[slot].fsm : ERROR;
        int spoiled = strcmp(how, "as serialized") != 0;
        begin("fmi2DeSerializeFMUstate(%zu bytes %s, into state %d)\n", n, how, target);
        fmi2Status status = checked(s, "fmi2DeSerializeFMUstate",
                                    f.deserialize(s->c, chance(0.05) ? NULL : bytes, n, into));
        if (status == fmi2OK && target >= 0)
            s->saved[target].fsm = spoiled ? ERROR : fsm_of;   /* a spoiled state accepted: no way back by it */
        if (status == fmi2OK && target < 0 && fresh) {
            begin("fmi2FreeFMUstate(the deserialized state)\n");
            checked(s, "fmi2FreeFMUstate", f.free_state(s->c, &fresh));
        }
        free(bytes);
        return;
    }
    }
}

static void debug_logging(Session *s, int valid)
{
    static const fmi2String CATEGORIES[] = {"logAll", "logStatusError", "nonsense", "%s%n", ""};
    size_t n = below(6);
    fmi2String *categories = array(n, sizeof *categories);
    for (size_t k = 0; k < n; k++)
        categories[k] = CATEGORIES[below(valid ? 2 : 5)];
    fmi2Boolean on = (fmi2Boolean)below(valid ? 2 : 3);
    begin("fmi2SetDebugLogging(%d, %zu)\n", (int)on, n);
    checked(s, "fmi2SetDebugLogging", f.debug_logging(s->c, on, n, n && !valid && chance(0.1) ? NULL : categories));
    free(categories);
}

static void status_call(Session *s)
{
    fmi2Status status_value = fmi2OK;
    fmi2Real real = 0.0;
    fmi2Integer integer = 0;
    fmi2Boolean boolean = fmi2False;
    fmi2String string = NULL;
    fmi2StatusKind kind = (fmi2StatusKind)below(4);
    switch (below(6)) {
    case 0: begin("fmi2GetStatus(%d)\n", (int)kind);
        checked(s, "fmi2GetStatus", f.status(s->c, kind, &status_value)); break;
    case 1: begin("fmi2GetRealStatus(%d)\n", (int)kind);
        checked(s, "fmi2GetRealStatus", f.real_status(s->c, kind, &real)); break;
    case 2: begin("fmi2GetIntegerStatus(%d)\n", (int)kind);
        checked(s, "fmi2GetIntegerStatus", f.integer_status(s->c, kind, &integer)); break;
    case 3: begin("fmi2GetBooleanStatus(%d)\n", (int)kind);
        checked(s, "fmi2GetBooleanStatus", f.boolean_status(s->c, kind, &boolean)); break;
    case 4: begin("fmi2GetStringStatus(%d)\n", (int)kind);
        checked(s, "fmi2GetStringStatus", f.string_status(s->c, kind, &string)); break;
    default: begin("fmi2CancelStep\n"); checked(s, "fmi2CancelStep", f.cancel_step(s->c)); break;
    }
}

static void derivative_call(Session *s)
{
    size_t n = draw_count(), m = draw_count();
    fmi2ValueReference *vr = array(n, sizeof *vr), *known = array(m, sizeof *known);
    fmi2Integer *order = array(n, sizeof *order);
    fmi2Real *value = array(n, sizeof *value), *dv = array(m, sizeof *dv);
    for (size_t k = 0; k < n; k++) {
        const Variable *v;
        vr[k] = draw_vr(REAL, &v), order[k] = (fmi2Integer)below(3), value[k] = hostile_real(1.0);
    }
    for (size_t k = 0; k < m; k++) {
        const Variable *v;
        known[k] = draw_vr(REAL, &v), dv[k] = hostile_real(1.0);
    }
    switch (below(3)) {
    case 0: begin("fmi2SetRealInputDerivatives(%zu)\n", n);
        checked(s, "fmi2SetRealInputDerivatives", f.input_derivatives(s->c, vr, n, order, value)); break;
    case 1: begin("fmi2GetRealOutputDerivatives(%zu)\n", n);
        checked(s, "fmi2GetRealOutputDerivatives", f.output_derivatives(s->c, vr, n, order, value)); break;
    default: begin("fmi2GetDirectionalDerivative(%zu, %zu)\n", n, m);
        checked(s, "fmi2GetDirectionalDerivative", f.directional(s->c, vr, n, known, m, dv, value)); break;
    }
    free(vr), free(known), free(order), free(value), free(dv);
}

static void platform_calls(Session *s)
{
    begin("fmi2GetTypesPlatform, fmi2GetVersion\n");
    const char *types = f.types_platform(), *version = f.version();
    s->calls += 2, total_calls += 2;
    if (!types || strcmp(types, "default") != 0 || !version || strcmp(version, "2.0") != 0)
        fail("fmi2GetTypesPlatform or fmi2GetVersion: '%s', '%s'", types ? types : "(NULL)",
             version ? version : "(NULL)");
}

/* -- the cases ------------------------------------------------------------------------------------------- */

/* what a life cycle calls next in order, from the state the host is in */
static int next_in_order(const Session *s)
{
    switch (s->fsm) {
    case INSTANTIATED: return chance(0.5) ? 0 : 1;          /* setupExperiment, enterInitializationMode */
    case INITIALIZATION: return chance(0.6) ? 2 : chance(0.5) ? 25 : 6;    /* exitInitializationMode, set values */
    case STEP_COMPLETE: return chance(0.6) ? 3 : chance(0.7) ? 25 : 6;      /* doStep, set inputs */
    case STEP_FAILED: return chance(0.5) ? 4 : 5;           /* terminate, reset */
    case TERMINATED: return chance(0.5) ? 5 : 24;           /* reset, freeInstance */
    default: return 24;
    }
}

/* a call FMI 2.0 allows after fmi2Error: reset, free, back to a state saved before, the getters, the FMU
 * state functions, debug logging */
static int after_error(const Session *s)
{
    int back = -1;
    for (int k = 0; k < MAX_STATES; k++)
        if (s->saved[k].pointer && s->saved[k].fsm != ERROR)
            back = k;
    unsigned draw = below(10);
    if (draw < 3)
        return 5;                                           /* reset */
    if (draw < 5 && back >= 0)
        return 100 + back;                                  /* setFMUstate of a state saved before the error */
    if (draw < 7)
        return 10 + (int)below(4);                          /* a getter (for diagnosis) */
    if (draw < 8)
        return 14;                                          /* the FMU state functions */
    if (draw < 9)
        return 20;                                          /* debug logging */
    return 24;                                              /* freeInstance */
}

static void call(Session *s, int which)
{
    if (which >= 100) {
        set_state(s, which - 100);
        return;
    }
    switch (which) {
    case 0: setup_experiment(s, 0); break;
    case 1: begin("fmi2EnterInitializationMode\n");
        if (checked(s, "fmi2EnterInitializationMode", f.enter(s->c)) == fmi2OK && s->fsm == INSTANTIATED)
            s->fsm = INITIALIZATION;
        break;
    case 2: begin("fmi2ExitInitializationMode\n");
        if (checked(s, "fmi2ExitInitializationMode", f.exit_init(s->c)) == fmi2OK && s->fsm == INITIALIZATION)
            s->fsm = STEP_COMPLETE, initialized++;
        break;
    case 3: stepped += do_step(s, 0) == fmi2OK; break;
    case 4: begin("fmi2Terminate\n");
        if (checked(s, "fmi2Terminate", f.terminate(s->c)) == fmi2OK)
            s->fsm = TERMINATED;
        break;
    case 5: begin("fmi2Reset\n");
        if (checked(s, "fmi2Reset", f.reset(s->c)) == fmi2OK)
            s->fsm = INSTANTIATED, s->time = 0.0;
        break;
    case 6: set_reals(s, chance(0.5) ? INPUT : PARAMETER, 0); break;
    case 7: set_ints(s, INTEGER, 0); break;
    case 8: set_ints(s, BOOLEAN, 0); break;
    case 9: set_strings(s, 0); break;
    case 10: case 11: case 12: case 13: get_values(s, (Kind)(which - 10), chance(0.2), NULL, NULL); break;
    case 14: hostile_state_call(s); break;
    case 20: debug_logging(s, 0); break;
    case 21: status_call(s); break;
    case 22: derivative_call(s); break;
    case 23: platform_calls(s); break;
    case 25: set_inputs(s); break;
    default: free_instance(s); break;
    }
}

static int draw_call(const Session *s)
{
    static const int ANY[] = {0, 1, 2, 3, 3, 3, 4, 5, 6, 6, 6, 7, 8, 9, 10, 10, 11, 12, 13, 14, 14, 14, 20, 21, 22, 23,
                              24};
    if (s->fsm == FATAL)
        return 24;
    if (s->fsm == ERROR)
        return after_error(s);
    return chance(0.7) ? next_in_order(s) : ANY[below(sizeof ANY / sizeof *ANY)];
}

static void hostile_case(long steps)
{
    Session s = {0};
    int lives = 1 + (int)below(3);
    for (int life = 0; life < lives; life++) {
        if (!instantiate(&s, chance(0.3)))
            continue;
        long length = 1 + (long)below(3 * (unsigned)steps);
        for (long k = 0; k < length && s.c; k++)
            call(&s, draw_call(&s));
        if (s.c)
            free_instance(&s);
    }
}

/* outputs of every Real read after each of `count` steps from where the instance is; into rows */
static void steps_read(Session *s, long count, double h, double *rows, size_t width)
{
    size_t n = 0;
    for (long k = 0; k < count; k++) {
        set_reals(s, INPUT, 1);
        begin("fmi2DoStep(%.17g, %.17g, 0)\n", s->time, h);
        checked(s, "fmi2DoStep", f.do_step(s->c, s->time, h, fmi2False));
        s->time += h;
        get_values(s, REAL, 1, rows ? rows + (size_t)k * width : NULL, &n);
    }
}

static void accepted_case(long steps)
{
    Session s = {0};
    size_t width = 0;
    for (size_t i = 0; i < n_variables; i++)
        width += variables[i].kind == REAL;
    s.accepted = 1;
    instantiate(&s, 1);
    int lives = 1 + (int)below(2);
    for (int life = 0; life < lives; life++) {
        double h = STEPS[below(3)];
        long count = 1 + (long)below((unsigned)steps), again = 1 + (long)below(8);
        if (chance(0.5))
            debug_logging(&s, 1);
        setup_experiment(&s, 1);
        if (chance(0.5))
            set_reals(&s, PARAMETER, 1), set_ints(&s, INTEGER, 1), set_ints(&s, BOOLEAN, 1), set_strings(&s, 1);
        begin("fmi2EnterInitializationMode\n");
        checked(&s, "fmi2EnterInitializationMode", f.enter(s.c));
        s.fsm = INITIALIZATION;
        set_reals(&s, INPUT, 1);
        if (chance(0.5))
            get_values(&s, REAL, 1, NULL, NULL);
        if (chance(0.3))
            get_state(&s, 0);
        begin("fmi2ExitInitializationMode\n");
        checked(&s, "fmi2ExitInitializationMode", f.exit_init(s.c));
        s.fsm = STEP_COMPLETE;
        steps_read(&s, count, h, NULL, width);
        for (int k = 0; k < 4; k++)
            get_values(&s, (Kind)k, 1, NULL, NULL);
        /* save, step on, go back (directly or through the bytes) and step again: the same bits */
        double *first = array((size_t)again * width, sizeof(double)), *second = array((size_t)again * width,
                                                                                        sizeof(double));
        double time = s.time;
        int slot = get_state(&s, 1);
        size_t size = 0;
        fmi2Byte *bytes = serialized(&s, slot, &size);
        steps_read(&s, again, h, first, width);
        if (chance(0.5)) {
            begin("fmi2DeSerializeFMUstate(%zu bytes, into state 2)\n", size);
            checked(&s, "fmi2DeSerializeFMUstate", f.deserialize(s.c, bytes, size, &s.saved[2].pointer));
            s.saved[2].fsm = STEP_COMPLETE;
            slot = 2;
        }
        set_state(&s, slot);
        s.time = time;
        steps_read(&s, again, h, second, width);
        if (memcmp(first, second, (size_t)again * width * sizeof(double)) != 0)
            fail("the steps after fmi2SetFMUstate differ from the steps after the state was saved");
        free(first), free(second), free(bytes);
        begin("fmi2Terminate\n");
        checked(&s, "fmi2Terminate", f.terminate(s.c));
        s.fsm = TERMINATED;
        for (int k = 0; k < 4; k++)
            get_values(&s, (Kind)k, 1, NULL, NULL);
        if (life + 1 < lives) {
            free_states(&s);
            begin("fmi2Reset\n");
            checked(&s, "fmi2Reset", f.reset(s.c));
            s.fsm = INSTANTIATED, s.time = 0.0;
        }
    }
    free_instance(&s);
}

/* -- main ------------------------------------------------------------------------------------------------ */

static void *symbol(void *library, const char *name)
{
    void *p = dlsym(library, name);
    if (!p) {
        fprintf(stderr, "%s: no symbol %s\n", binary, name);
        exit(2);
    }
    return p;
}

static void load(void)
{
    void *library = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "cannot load %s: %s\n", binary, dlerror());
        exit(2);
    }
#define LOAD(field, name) *(void **)(&f.field) = symbol(library, name)
    LOAD(types_platform, "fmi2GetTypesPlatform"), LOAD(version, "fmi2GetVersion");
    LOAD(debug_logging, "fmi2SetDebugLogging"), LOAD(instantiate, "fmi2Instantiate");
    LOAD(free_instance, "fmi2FreeInstance"), LOAD(setup, "fmi2SetupExperiment");
    LOAD(enter, "fmi2EnterInitializationMode"), LOAD(exit_init, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate"), LOAD(reset, "fmi2Reset");
    LOAD(get_real, "fmi2GetReal"), LOAD(get_integer, "fmi2GetInteger"), LOAD(get_boolean, "fmi2GetBoolean");
    LOAD(get_string, "fmi2GetString"), LOAD(set_real, "fmi2SetReal"), LOAD(set_integer, "fmi2SetInteger");
    LOAD(set_boolean, "fmi2SetBoolean"), LOAD(set_string, "fmi2SetString");
    LOAD(get_state, "fmi2GetFMUstate"), LOAD(set_state, "fmi2SetFMUstate"), LOAD(free_state, "fmi2FreeFMUstate");
    LOAD(serialized_size, "fmi2SerializedFMUstateSize"), LOAD(serialize, "fmi2SerializeFMUstate");
    LOAD(deserialize, "fmi2DeSerializeFMUstate"), LOAD(directional, "fmi2GetDirectionalDerivative");
    LOAD(input_derivatives, "fmi2SetRealInputDerivatives");
    LOAD(output_derivatives, "fmi2GetRealOutputDerivatives"), LOAD(do_step, "fmi2DoStep");
    LOAD(cancel_step, "fmi2CancelStep"), LOAD(status, "fmi2GetStatus"), LOAD(real_status, "fmi2GetRealStatus");
    LOAD(integer_status, "fmi2GetIntegerStatus"), LOAD(boolean_status, "fmi2GetBooleanStatus");
    LOAD(string_status, "fmi2GetStringStatus");
#undef LOAD
}

static void parse_variable(const char *spec)
{
    static const char *const KINDS[] = {"rp", "ri", "ro", "ip", "ib", "bp", "bo", "sp"};
    static const Kind KIND[] = {REAL, REAL, REAL, INTEGER, INTEGER, BOOLEAN, BOOLEAN, STRING};
    static const Role ROLE[] = {PARAMETER, INPUT, OUTPUT, PARAMETER, PARAMETER, PARAMETER, OUTPUT, PARAMETER};
    const char *colon = strchr(spec, ':');
    size_t k = 0;
    while (k < 8 && !(colon && (size_t)(colon - spec) == strlen(KINDS[k]) && strncmp(spec, KINDS[k], 2) == 0))
        k++;
    if (k == 8 || n_variables == MAX_VARIABLES) {
        fprintf(stderr, "bad variable %s (KIND:VR[=START], KIND one of rp ri ro ip ib bp bo sp)\n", spec);
        exit(2);
    }
    Variable *v = &variables[n_variables++];
    char *end;
    v->kind = KIND[k], v->role = ROLE[k], v->costly = k == 4;
    v->vr = (fmi2ValueReference)strtoul(colon + 1, &end, 10);
    max_vr = v->vr > max_vr ? v->vr : max_vr;
    if (*end == '=') {
        v->has_start = 1;
        v->text = end + 1;
        v->start = v->kind == BOOLEAN ? (strcmp(end + 1, "true") == 0 || strcmp(end + 1, "1") == 0)
                                      : v->kind == STRING ? 0.0 : strtod(end + 1, NULL);
    }
}

int main(int argc, char **argv)
{
    long first = 0, cases = 100, steps = 40;
    int a = 1;
    for (; a + 1 < argc && strncmp(argv[a], "--", 2) == 0; a += 2) {
        if (strcmp(argv[a], "--first") == 0)
            first = atol(argv[a + 1]);
        else if (strcmp(argv[a], "--cases") == 0)
            cases = atol(argv[a + 1]);
        else if (strcmp(argv[a], "--seed") == 0)
            seed = strtoull(argv[a + 1], NULL, 10);
        else if (strcmp(argv[a], "--steps") == 0)
            steps = atol(argv[a + 1]);
        else
            break;
    }
    if (argc - a < 4 || steps < 1) {
        fprintf(stderr, "usage: fuzz [--first K] [--cases N] [--seed S] [--steps MAX] BINARY GUID RESOURCES SPEC...\n");
        return 2;
    }
    binary = argv[a], guid = argv[a + 1], resources = argv[a + 2];
    size_t used = (size_t)snprintf(reproduce, sizeof reproduce, "%s --seed %llu --steps %ld", argv[0], seed, steps);
    for (int k = a; k < argc && used < sizeof reproduce; k++)
        used += (size_t)snprintf(reproduce + used, sizeof reproduce - used, " '%s'", argv[k]);
    for (a += 3; a < argc; a++)
        parse_variable(argv[a]);
    if (!n_variables) {
        fprintf(stderr, "no variables given\n");
        return 2;
    }
    load();
    static const int SIGNALS[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGALRM};
    for (size_t k = 0; k < sizeof SIGNALS / sizeof *SIGNALS; k++)
        signal(SIGNALS[k], died);
    long accepted = 0;
    for (case_number = first; case_number < first + cases; case_number++) {
        rng = seed * 0x100000001b3ULL ^ (uint64_t)case_number * 0x9e3779b97f4a7c15ULL;
        next();
        traced = 0, trace[0] = '\0';
        snprintf(case_line, sizeof case_line, "FUZZ DIED in case %ld (seed %llu) of %s; reproduce: add --first %ld "
                 "--cases 1 to the command\n", case_number, seed, binary, case_number);
        alarm(CASE_SECONDS);
        if (case_number % 6 == 0)           /* every sixth case a valid life cycle */
            accepted++, accepted_case(steps);
        else
            hostile_case(steps);
        alarm(0);
    }
#if defined(__SANITIZE_ADDRESS__)
    if (__lsan_do_recoverable_leak_check())
        fail("memory left allocated after cases %ld to %ld (LeakSanitizer's report above); run fewer cases to find "
             "the one", first, first + cases - 1);
#endif
    printf("%ld cases: %ld accepted, %ld hostile, %ld calls (statuses: %ld ok, %ld warning, %ld discard, %ld error, "
           "%ld fatal); hostile cases initialized %ld times and took %ld steps\n", cases, accepted, cases - accepted,
           total_calls, statuses[0], statuses[1], statuses[2], statuses[3], statuses[4], initialized, stepped);
    return 0;
}
