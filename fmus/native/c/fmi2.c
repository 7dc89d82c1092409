/* FMI 2.0 co-simulation for every native model: the life cycle, the mode checks and their messages
 * (those of fmus/base.py, word for word), get and set through the generated table, FMU state save,
 * restore and serialization, and logging through the host's logger with the instance name.
 *
 * Statuses: a refused call returns fmi2Error (pythonfmu can only say fmi2Fatal), a step the model
 * cannot take fmi2Discard, as pythonfmu does. Nothing is allocated after instantiation but the FMU
 * states the host asks for; everything allocated is freed by fmi2FreeInstance and fmi2FreeFMUstate.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"

#define MAGIC "cdpr-cosim native FMU state 2"

typedef struct {
    char magic[sizeof MAGIC];
    char guid[sizeof MODEL_GUID];
    unsigned long long digest;    /* serialized: of the bytes after the header (digest()); 0 in memory */
    Values values;
} Snapshot;                   /* followed by the model's state */

static const char *const CATEGORIES[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                         "logStatusFatal"};

/* -- logging and reasons ------------------------------------------------------------------------ */

static void vlog(Instance *c, fmi2Status status, const char *format, va_list args)
{
    char text[REASON_CAPACITY + 256];
    if (status == fmi2OK && !c->logging)
        return;
    vsnprintf(text, sizeof text, format, args);
    /* the name and the text go in as arguments, never as the format: a '%' in a name or value stays itself;
     * the name is not copied into the text, so that no length of it crowds out the reason */
    c->callbacks.logger(c->callbacks.componentEnvironment, c->name, status, CATEGORIES[status <= fmi2Fatal ? status : 0],
                        "%s: %s", c->name, text);
}

void native_log(Instance *c, fmi2Status status, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vlog(c, status, format, args);
    va_end(args);
}

int native_refuse(Instance *c, const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(c->reason, sizeof c->reason, format, args);
    va_end(args);
    return REFUSED;
}

/* Python's repr() of a float: the shortest digits that read back as the same double, in fixed
 * notation (with ".0" if whole) while the decimal point falls within 16 digits, else as "1.5e+16". */
const char *native_repr(double value, char *buffer, size_t size)
{
    char mantissa[40], text[64];
    int precision, count = 0, used = 0;
    if (isnan(value) || isinf(value))
        return snprintf(buffer, size, "%s", isnan(value) ? "nan" : value > 0 ? "inf" : "-inf"), buffer;
    for (precision = 1; precision < 17; precision++) {
        snprintf(mantissa, sizeof mantissa, "%.*e", precision - 1, value);
        if (strtod(mantissa, NULL) == value)
            break;
    }
    snprintf(mantissa, sizeof mantissa, "%.*e", precision - 1, value);
    char digits[20];
    for (const char *p = mantissa; *p != 'e'; p++)          /* [-]d[.ddd]e[+-]xx */
        if (*p >= '0' && *p <= '9')
            digits[count++] = *p;
    int exponent = atoi(strchr(mantissa, 'e') + 1), point = exponent + 1;   /* digits before the point */
    if (signbit(value))
        text[used++] = '-';
    if (point <= -4 || point > 16) {
        text[used++] = digits[0];
        if (count > 1) {
            text[used++] = '.';
            for (int i = 1; i < count; i++)
                text[used++] = digits[i];
        }
        used += snprintf(text + used, sizeof text - (size_t)used, "e%c%02d", exponent < 0 ? '-' : '+',
                         exponent < 0 ? -exponent : exponent);
    } else if (point <= 0) {                                 /* 0.000ddd */
        text[used++] = '0';
        text[used++] = '.';
        for (int i = point; i < 0; i++)
            text[used++] = '0';
        for (int i = 0; i < count; i++)
            text[used++] = digits[i];
    } else {                                                 /* ddd.ddd, ddd00.0 */
        for (int i = 0; i < count || i < point; i++) {
            if (i == point)
                text[used++] = '.';
            text[used++] = i < count ? digits[i] : '0';
        }
        if (point >= count) {
            text[used++] = '.';
            text[used++] = '0';
        }
    }
    text[used] = '\0';
    snprintf(buffer, size, "%s", text);
    return buffer;
}

/* Python's repr() of a str, for the values of String parameters in messages. */
static const char *string_repr(const char *value, char *buffer, size_t size)
{
    char quote = strchr(value, '\'') && !strchr(value, '"') ? '"' : '\'';
    size_t used = 0;
    buffer[used++] = quote;
    for (const unsigned char *p = (const unsigned char *)value; *p && used + 6 < size; p++) {
        if (*p == '\\' || *p == (unsigned char)quote)
            used += (size_t)snprintf(buffer + used, size - used, "\\%c", *p);
        else if (*p == '\n' || *p == '\r' || *p == '\t')
            used += (size_t)snprintf(buffer + used, size - used, "\\%c", *p == '\n' ? 'n' : *p == '\r' ? 'r' : 't');
        else if (*p < 0x20 || *p == 0x7f)
            used += (size_t)snprintf(buffer + used, size - used, "\\x%02x", *p);
        else
            buffer[used++] = (char)*p;
    }
    buffer[used++] = quote;
    buffer[used] = '\0';
    return buffer;
}

const char *native_unit(fmi2ValueReference vr)
{
    return vr < VARIABLE_COUNT ? VARIABLES[vr].unit : "";
}

/* -- values --------------------------------------------------------------------------------------- */

static void *place(Instance *c, const Variable *variable)
{
    return (char *)&c->values.v + variable->offset;
}

static double real_of(Instance *c, const Variable *variable)
{
    return *(double *)place(c, variable);
}

double *native_derived(Instance *c, size_t count)
{
    if (count > c->derived_count) {
        double *grown = realloc(c->derived, count * sizeof *grown);
        if (!grown) {
            native_refuse(c, "out of memory for %zu values derived from the parameters", count);
            return NULL;
        }
        c->derived = grown, c->derived_count = count;
    }
    return c->derived;
}

int native_require_below(Instance *c, fmi2ValueReference low, fmi2ValueReference high)
{
    const Variable *a = &VARIABLES[low], *b = &VARIABLES[high];
    double x = real_of(c, a), y = real_of(c, b);
    return x < y ? 0 : native_refuse(c, "%s = %g%s must be below %s = %g%s", a->name, x, a->unit, b->name, y, b->unit);
}

int native_finite_state(Instance *c, const double *state, const fmi2ValueReference *published, size_t n)
{
    char repr[REPR_CAPACITY];
    for (size_t i = 0; i < n; i++)
        if (!isfinite(state[i]))
            return native_refuse(c, "state %s = %s%s is not finite", VARIABLES[published[i]].name,
                                 native_repr(state[i], repr, sizeof repr), VARIABLES[published[i]].unit);
    return 0;
}

/* fmus/base.py's _check_parameters: bounds of the Real parameters in declaration order, then choices. */
static int check_parameters(Instance *c)
{
    char repr[REPR_CAPACITY], text[REASON_CAPACITY], allowed[REASON_CAPACITY];
    for (size_t i = 0; i < VARIABLE_COUNT; i++) {
        const Variable *p = &VARIABLES[i];
        if (p->type != TYPE_REAL || p->causality != CAUSALITY_PARAMETER)
            continue;
        double v = real_of(c, p);
        if (!isfinite(v))
            return native_refuse(c, "parameter %s = %s%s is not finite", p->name, native_repr(v, repr, sizeof repr),
                                 p->unit);
        if (p->has_minimum && (p->strict ? v <= p->minimum : v < p->minimum))
            return native_refuse(c, "parameter %s = %g%s must be %s %g", p->name, v, p->unit, p->strict ? ">" : ">=",
                                 p->minimum);
        if (p->has_maximum && v > p->maximum)
            return native_refuse(c, "parameter %s = %g%s must be <= %g", p->name, v, p->unit, p->maximum);
    }
    for (size_t i = 0; i < VARIABLE_COUNT; i++) {
        const Variable *p = &VARIABLES[i];
        if (!p->choices)
            continue;
        const char *value = place(c, p);
        int found = 0;
        size_t used = 0;
        allowed[0] = '\0';
        for (const char *const *choice = p->choices; *choice; choice++) {
            found |= strcmp(value, *choice) == 0;
            used += (size_t)snprintf(allowed + used, sizeof allowed - used, "%s%s", used ? ", " : "",
                                     string_repr(*choice, text, sizeof text));
        }
        if (!found)
            return native_refuse(c, "parameter %s = %s must be one of %s", p->name,
                                 string_repr(value, text, sizeof text), allowed);
    }
    return 0;
}

static int evaluate_outputs(Instance *c)
{
    if (model_evaluate(c)) {
        native_log(c, fmi2Error, "outputs at t = %.6g s could not be evaluated: %s", c->values.time, c->reason);
        return REFUSED;
    }
    c->values.stale = 0;
    return 0;
}

int native_refresh(Instance *c)
{
    return c->values.stale ? evaluate_outputs(c) : 0;
}

/* Outputs read in Initialization Mode come from the parameters set so far, not the start values:
 * masters such as libcosim propagate them there before the first step. */
static int readable(Instance *c)
{
    if (c->values.mode == INITIALIZATION) {
        if (check_parameters(c) || model_initialize(c)) {
            native_log(c, fmi2Error, "outputs in initialization mode could not be computed: %s", c->reason);
            return REFUSED;
        }
        c->values.mode = PROVISIONAL;
        c->values.stale = 1;
    }
    return native_refresh(c);
}

static const Variable *lookup(Instance *c, const char *call, fmi2ValueReference vr, Type type)
{
    static const char *const TYPES[] = {"Real", "Integer", "Boolean", "String"};
    if (vr < VARIABLE_COUNT && VARIABLES[vr].type == type)
        return &VARIABLES[vr];
    native_log(c, fmi2Error, "%s refused: no %s variable has value reference %u", call, TYPES[type], vr);
    return NULL;
}

#define CHECK_INSTANCE(c)                  \
    do {                                   \
        if (!(c))                          \
            return fmi2Error;              \
    } while (0)

static int arrays_given(Instance *c, const char *call, size_t nvr, const void *vr, const void *value)
{
    if (nvr && (!vr || !value)) {
        native_log(c, fmi2Error, "%s refused: %zu value references and no array of them or of the values", call, nvr);
        return 0;
    }
    return 1;
}

/* What setReal and the others check before they write anything (fmus/base.py's _refuse_set), and
 * what they change after: a parameter set in Initialization Mode makes the outputs read there be
 * computed again; anything set once initialization began makes the outputs stale. */
static fmi2Status refuse_set(Instance *c, const char *call, const char *reason)
{
    native_log(c, fmi2Error, "%s at t = %.6g s refused: %s", call, c->values.time, reason);
    return fmi2Error;
}

static int settable(Instance *c, const Variable *variable, char *reason, size_t size)
{
    if (variable->causality == CAUSALITY_OUTPUT) {
        snprintf(reason, size, "output %s cannot be set", variable->name);
        return 0;
    }
    if (variable->causality == CAUSALITY_PARAMETER && c->values.mode == STEPPING) {
        snprintf(reason, size, "parameter %s is fixed: it cannot be set after initialization", variable->name);
        return 0;
    }
    return 1;
}

static void after_set(Instance *c, int parameters)
{
    if (parameters && c->values.mode == PROVISIONAL)
        c->values.mode = INITIALIZATION;
    if (c->values.mode != INSTANTIATED)
        c->values.stale = 1;
}

/* -- FMI: instances ------------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuResourceLocation, (void)visible;            /* no resources: the robot is compiled in */
    if (!functions || !functions->logger)
        return NULL;
    const char *name = instanceName ? instanceName : "";
    const char *problem = fmuType != fmi2CoSimulation ? "is a co-simulation FMU only (fmuType fmi2CoSimulation)"
                          : !fmuGUID || strcmp(fmuGUID, MODEL_GUID) ? "was given another GUID than its model "
                                                                      "description's" : NULL;
    if (problem) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "%s: fmi2Instantiate refused: %s %s", name, MODEL_IDENTIFIER, problem);
        return NULL;
    }
    Instance *c = calloc(1, sizeof *c);
    size_t length = strlen(name);
    if (c) {
        c->name = malloc(length + 1);
        c->state = calloc(1, model_state_size() ? model_state_size() : 1);
    }
    if (!c || !c->name || !c->state) {
        if (c)
            free(c->name), free(c->state);
        free(c);
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "%s: fmi2Instantiate refused: out of memory", name);
        return NULL;
    }
    memcpy(c->name, name, length + 1);
    c->callbacks = *functions;
    c->logging = loggingOn != fmi2False;
    c->values.mode = INSTANTIATED;
    variables_start(&c->values.v);
    return c;
}

void fmi2FreeInstance(fmi2Component component)
{
    Instance *c = component;
    if (!c)
        return;
    free(c->derived);
    free(c->state);
    free(c->name);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    (void)nCategories, (void)categories;                 /* every category: they are few */
    c->logging = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    c->values.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    c->values.mode = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    c->values.mode = INSTANTIATED;                      /* until the state is built: doStep stays refused */
    c->values.stale = 0;
    if (check_parameters(c) || model_initialize(c) || model_evaluate(c)) {
        native_log(c, fmi2Error, "initialization refused: %s", c->reason);
        return fmi2Error;
    }
    c->values.mode = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component)
{
    CHECK_INSTANCE(component);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    memset(&c->values, 0, sizeof c->values);
    c->values.mode = INSTANTIATED;
    variables_start(&c->values.v);
    memset(c->state, 0, model_state_size());
    return fmi2OK;
}

/* -- FMI: values ---------------------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!arrays_given(c, "getReal", nvr, vr, value) || readable(c))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *variable = lookup(c, "getReal", vr[i], TYPE_REAL);
        if (!variable)
            return fmi2Error;
        value[i] = real_of(c, variable);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!arrays_given(c, "getInteger", nvr, vr, value))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *variable = lookup(c, "getInteger", vr[i], TYPE_INTEGER);
        if (!variable)
            return fmi2Error;
        value[i] = *(const fmi2Integer *)place(c, variable);
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!arrays_given(c, "getBoolean", nvr, vr, value) || readable(c))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *variable = lookup(c, "getBoolean", vr[i], TYPE_BOOLEAN);
        if (!variable)
            return fmi2Error;
        value[i] = *(const fmi2Boolean *)place(c, variable);
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!arrays_given(c, "getString", nvr, vr, value))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *variable = lookup(c, "getString", vr[i], TYPE_STRING);
        if (!variable)
            return fmi2Error;
        value[i] = place(c, variable);
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *c = component;
    char reason[REASON_CAPACITY], repr[REPR_CAPACITY];
    int parameters = 0;
    CHECK_INSTANCE(c);
    if (!arrays_given(c, "setReal", nvr, vr, value))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *variable = lookup(c, "setReal", vr[i], TYPE_REAL);
        if (!variable)
            return fmi2Error;
        if (!settable(c, variable, reason, sizeof reason))
            return refuse_set(c, "setReal", reason);
        if (variable->causality == CAUSALITY_INPUT && !isfinite(value[i])) {
            snprintf(reason, sizeof reason, "input %s = %s is not finite", variable->name,
                     native_repr(value[i], repr, sizeof repr));
            return refuse_set(c, "setReal", reason);
        }
        parameters |= variable->causality == CAUSALITY_PARAMETER;
    }
    for (size_t i = 0; i < nvr; i++)
        *(double *)place(c, &VARIABLES[vr[i]]) = value[i];
    after_set(c, parameters);
    return fmi2OK;
}

/* setInteger, setBoolean, setString: parameters only (the models have no such inputs) */
static fmi2Status check_parameters_set(Instance *c, const char *call, const fmi2ValueReference vr[], size_t nvr,
                                       Type type, const void *value)
{
    char reason[REASON_CAPACITY];
    if (!arrays_given(c, call, nvr, vr, value))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const Variable *variable = lookup(c, call, vr[i], type);
        if (!variable)
            return fmi2Error;
        if (!settable(c, variable, reason, sizeof reason))
            return refuse_set(c, call, reason);
    }
    return fmi2OK;
}

/* setInteger and setBoolean: fmi2Integer and fmi2Boolean are both int */
static fmi2Status set_ints(fmi2Component component, const char *call, Type type, const fmi2ValueReference vr[],
                           size_t nvr, const int value[])
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (check_parameters_set(c, call, vr, nvr, type, value) != fmi2OK)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        *(int *)place(c, &VARIABLES[vr[i]]) = type == TYPE_BOOLEAN ? (value[i] ? fmi2True : fmi2False) : value[i];
    after_set(c, nvr > 0);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    return set_ints(c, "setInteger", TYPE_INTEGER, vr, nvr, value);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return set_ints(c, "setBoolean", TYPE_BOOLEAN, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    Instance *c = component;
    char reason[REASON_CAPACITY];
    CHECK_INSTANCE(c);
    if (check_parameters_set(c, "setString", vr, nvr, TYPE_STRING, value) != fmi2OK)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        if (!value[i] || strlen(value[i]) >= STRING_CAPACITY) {
            snprintf(reason, sizeof reason, "parameter %s: %s", VARIABLES[vr[i]].name, value[i] ?
                     "the value is longer than this FMU holds (" STRING_LIMIT ")" : "no value (NULL)");
            return refuse_set(c, "setString", reason);
        }
    }
    for (size_t i = 0; i < nvr; i++)
        strcpy(place(c, &VARIABLES[vr[i]]), value[i]);
    after_set(c, nvr > 0);
    return fmi2OK;
}

/* -- FMI: stepping -------------------------------------------------------------------------------- */

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    (void)noSetFMUStatePriorToCurrentPoint;
    double t = currentCommunicationPoint, h = communicationStepSize;
    if (c->values.mode != STEPPING) {
        native_log(c, fmi2Error, "doStep at t = %.6g s refused: called before initialization", t);
        return fmi2Error;
    }
    if (model_step(c, t, h)) {
        native_log(c, fmi2Error, "doStep from t = %.6g s to %.6g s failed: %s", t, t + h, c->reason);
        return fmi2Discard;
    }
    c->values.time = t + h;
    c->values.stale = 1;          /* outputs are evaluated when first read: often inputs change first */
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component component)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    native_log(c, fmi2Error, "cancelStep refused: doStep never returns fmi2Pending");
    return fmi2Error;
}

static fmi2Status no_status(fmi2Component component, const char *call)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    native_log(c, fmi2Error, "%s refused: doStep never returns fmi2Pending, and a failed step keeps no status",
               call);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s, (void)value;
    return no_status(c, "getStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    (void)s, (void)value;
    return no_status(c, "getRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s, (void)value;
    return no_status(c, "getIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)s, (void)value;
    return no_status(c, "getBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s, (void)value;
    return no_status(c, "getStringStatus");
}

static fmi2Status not_provided(fmi2Component component, const char *call, const char *why)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    native_log(c, fmi2Error, "%s refused: %s", call, why);
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_provided(c, "setRealInputDerivatives", "inputs are held over a step (canInterpolateInputs false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr, (void)nvr, (void)order, (void)value;
    return not_provided(c, "getRealOutputDerivatives", "no output derivatives (maxOutputDerivativeOrder 0)");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return not_provided(c, "getDirectionalDerivative", "no directional derivatives (providesDirectionalDerivative "
                                                      "false)");
}

/* -- FMI: FMU state ------------------------------------------------------------------------------- */

static size_t snapshot_size(void)
{
    return sizeof(Snapshot) + model_state_size();
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!FMUstate)
        return not_provided(c, "getFMUstate", "no place (NULL) to put the state");
    Snapshot *s = *FMUstate ? *FMUstate : calloc(1, snapshot_size());
    if (!s)
        return not_provided(c, "getFMUstate", "out of memory");
    memcpy(s->magic, MAGIC, sizeof MAGIC);
    memcpy(s->guid, MODEL_GUID, sizeof MODEL_GUID);
    memcpy(&s->values, &c->values, sizeof c->values);
    memcpy(s + 1, c->state, model_state_size());
    *FMUstate = s;
    return fmi2OK;
}

/* FNV-1a over the bytes of a snapshot after its header (maybe unaligned): serialized bytes changed anywhere
 * are refused, rather than restored into values and a model state (counts, indices) that no step expects */
static unsigned long long digest(const void *bytes)
{
    const unsigned char *b = (const unsigned char *)bytes + offsetof(Snapshot, values);
    unsigned long long hash = 0xcbf29ce484222325ULL;
    for (size_t i = 0; i < snapshot_size() - offsetof(Snapshot, values); i++)
        hash = (hash ^ b[i]) * 0x100000001b3ULL;
    return hash;
}

/* whether the bytes (of a state, or serialized: maybe unaligned) begin as this model's states do */
static int ours(const void *bytes)
{
    const char *b = bytes;
    return b && memcmp(b + offsetof(Snapshot, magic), MAGIC, sizeof MAGIC) == 0
           && memcmp(b + offsetof(Snapshot, guid), MODEL_GUID, sizeof MODEL_GUID) == 0;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate FMUstate)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    const Snapshot *s = FMUstate;
    if (!ours(s))
        return not_provided(c, "setFMUstate", "not an FMU state of " MODEL_IDENTIFIER " (" MODEL_GUID ")");
    memcpy(&c->values, &s->values, sizeof c->values);
    c->values.stale = c->values.mode == PROVISIONAL || c->values.mode == STEPPING;
    /* as fmus/base.py: initialize() from the restored parameters, then the state put back; the
     * outputs are evaluated again when read */
    if (c->values.stale && model_initialize(c)) {
        native_log(c, fmi2Error, "setFMUstate refused: the state's parameters do not initialize: %s", c->reason);
        return fmi2Error;
    }
    memcpy(c->state, s + 1, model_state_size());
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *FMUstate)
{
    CHECK_INSTANCE(component);
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate FMUstate, size_t *size)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!ours(FMUstate) || !size)
        return not_provided(c, "serializedFMUstateSize", "not an FMU state of " MODEL_IDENTIFIER);
    *size = snapshot_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    if (!ours(FMUstate) || !serializedState || size < snapshot_size())
        return not_provided(c, "serializeFMUstate", "not an FMU state of " MODEL_IDENTIFIER ", or too small a buffer");
    unsigned long long check;
    memcpy(serializedState, FMUstate, snapshot_size());
    check = digest(serializedState);
    memcpy(serializedState + offsetof(Snapshot, digest), &check, sizeof check);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    Instance *c = component;
    CHECK_INSTANCE(c);
    unsigned long long check = 0;
    if (serializedState && size == snapshot_size())
        memcpy(&check, serializedState + offsetof(Snapshot, digest), sizeof check);
    if (!serializedState || !FMUstate || size != snapshot_size() || !ours(serializedState)
        || check != digest(serializedState))
        return not_provided(c, "deSerializeFMUstate", "the bytes are not a serialized FMU state of " MODEL_IDENTIFIER
                                                      " (" MODEL_GUID ")");
    Snapshot *s = *FMUstate ? *FMUstate : malloc(snapshot_size());
    if (!s)
        return not_provided(c, "deSerializeFMUstate", "out of memory");
    memcpy(s, serializedState, snapshot_size());
    s->digest = 0;
    *FMUstate = s;
    return fmi2OK;
}
