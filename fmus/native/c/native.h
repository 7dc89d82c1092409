/* The contract between the FMI plumbing (fmi2.c, one for every model), the variable table generated for
 * a model and robot (variables.h, variables.c: fmus/native/generate.py) and a model's equations (one
 * C file per model in models/).
 *
 * The plumbing follows fmus/base.py's life cycle, mode for mode and message for message:
 *
 *   INSTANTIATED    variables hold their start values or what the host set; doStep is refused
 *   INITIALIZATION  parameters and inputs may be set; the first output read builds the state
 *   PROVISIONAL     still Initialization Mode: the parameters were checked and model_initialize() ran,
 *                   so that outputs read here come from the parameters set so far
 *   STEPPING        exitInitializationMode succeeded: doStep advances the time, a fixed parameter set
 *                   now is refused
 *
 * An FMU state holds the values and the model's state; restored in PROVISIONAL or STEPPING, it has
 * model_initialize() run again from the restored parameters before the model's state is put back (as
 * fmus/base.py re-runs initialize()): what it derives into native_derived() need not be saved.
 *
 * Outputs are stale once a step is taken or an input or parameter is set, and evaluated again
 * (model_evaluate) when the host next reads a Real or Boolean, or when model_step asks for them
 * (native_refresh). A model function returns 0, or REFUSED after native_refuse() said why: the
 * plumbing then logs the reason, prefixed by the call as fmus/base.py words it.
 */
#ifndef CDPR_NATIVE_H
#define CDPR_NATIVE_H

#include <stddef.h>

#include "fmi2Functions.h"

#define REFUSED (-1)
#define REASON_CAPACITY 2048
#define STRING_CAPACITY 256           /* bytes of a String parameter's value, its terminating zero included */
#define STRING_LIMIT "255 bytes"

#include "variables.h"                /* Variables, the robot's counts, MODEL_IDENTIFIER and MODEL_GUID */

typedef enum { INSTANTIATED, INITIALIZATION, PROVISIONAL, STEPPING } Mode;
typedef enum { TYPE_REAL, TYPE_INTEGER, TYPE_BOOLEAN, TYPE_STRING } Type;
typedef enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT } Causality;

/* One row of the generated table: a variable by value reference (the table's index). */
typedef struct {
    const char *name;         /* as in modelDescription.xml: "A_x[2]" */
    const char *unit;         /* "" for a dimensionless or non-Real variable, else " kg" (as messages print it) */
    Type type;
    Causality causality;
    size_t offset;            /* of its value in Variables */
    int has_minimum, has_maximum, strict;   /* strict: the minimum is exclusive */
    double minimum, maximum;
    const char *const *choices;             /* a String parameter's allowed values, NULL-terminated, or NULL */
} Variable;

/* What an FMU state holds: everything but the callbacks and the name. */
typedef struct {
    Mode mode;
    int stale;                /* outputs to evaluate before the next read */
    double time;
    Variables v;
} Values;

typedef struct {
    fmi2CallbackFunctions callbacks;   /* a copy: the host may free its own after instantiation */
    char *name;
    int logging;
    Values values;
    void *state;              /* the model's own, model_state_size() bytes, plain data (no pointers) */
    double *derived;          /* what model_initialize() derives from the parameters and a state need not hold */
    size_t derived_count;
    char reason[REASON_CAPACITY];
} Instance;

/* generated (variables.c) */
extern const Variable VARIABLES[];
extern const size_t VARIABLE_COUNT;
void variables_start(Variables *v);

/* a model's equations (models/<model>.c) */
size_t model_state_size(void);
int model_initialize(Instance *c);            /* parameters checked: build the state */
int model_evaluate(Instance *c);              /* every output from the state, the inputs and the time */
int model_step(Instance *c, double t, double h);

/* The messages' printf is C99's (%zu, two-digit exponents); under mingw-w64 that is mingw's own, which
 * __USE_MINGW_ANSI_STDIO selects (the win64 build defines it), not the C runtime DLL's */
#if defined(__MINGW_PRINTF_FORMAT)
#define NATIVE_PRINTF __MINGW_PRINTF_FORMAT
#else
#define NATIVE_PRINTF printf
#endif

/* for the models (fmi2.c) */
int native_refuse(Instance *c, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(NATIVE_PRINTF, 2, 3)))
#endif
    ;
void native_log(Instance *c, fmi2Status status, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(NATIVE_PRINTF, 3, 4)))
#endif
    ;
int native_refresh(Instance *c);              /* evaluate the outputs if stale (model_step's inputs) */
double *native_derived(Instance *c, size_t count);   /* count doubles of derived data, or NULL (refused) */
int native_require_below(Instance *c, fmi2ValueReference low, fmi2ValueReference high);  /* fmus/base.py's */
int native_finite_state(Instance *c, const double *state, const fmi2ValueReference *published, size_t n);
const char *native_repr(double value, char *buffer, size_t size);   /* Python's repr() of a float */
const char *native_unit(fmi2ValueReference vr);                     /* " kg", or "" */

#define REPR_CAPACITY 32

#endif
