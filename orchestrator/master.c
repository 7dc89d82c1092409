/* The master's stepping loop in C: the program of orchestrator/exchange.py's Exchange carried out
 * at each communication point of a block of steps, the same calls with the same arguments in the
 * same order as its Python loop, so that the results are the same bits.
 *
 * From Python every call through ctypes costs ~0.4 us, whatever the FMU: with native FMUs that
 * was most of a step. Here a call costs what a C call costs. The loop returns at the end of each
 * block (the master checks the rows for NaN and hands them on between blocks) and at the first
 * call that does not return fmi2OK, saying which.
 *
 * Plain C99, no Python headers: the library depends on no Python version. The FMI functions are
 * called through the types of fmi2Functions.h, written out here to need no header.
 */
#include <stddef.h>
#include <string.h>

typedef int (*cdpr_access)(void *component, const unsigned int *vrs, size_t n, void *values);
typedef int (*cdpr_do_step)(void *component, double t, double h, int no_set_prior_state);

enum cdpr_kind {
    CDPR_CALL = 0,              /* access(component, vrs, n, destination): getReal, setReal, ... */
    CDPR_COPY_REAL = 1,         /* n doubles from source to destination */
    CDPR_COPY_BOOLEAN = 2,      /* n fmi2Booleans (int) from source to destination */
    CDPR_BOOLEAN_TO_REAL = 3    /* n fmi2Booleans from source as doubles into destination (the row) */
};

typedef struct {
    int kind;                   /* enum cdpr_kind */
    cdpr_access access;
    void *component;
    const unsigned int *vrs;
    size_t n;
    void *destination;
    const void *source;
} cdpr_instruction;

typedef struct {
    cdpr_do_step do_step;
    void *component;
} cdpr_stepper;

/* Communication points first .. last (0 = t0) of a run whose point k is at t0 + k h: at each k > 0
 * every stepper steps from t0 + (k - 1) h by h, then at each k the program runs with the row's
 * time t0 + k h, and the row is recorded as rows[k].
 *
 * Returns 0 when every call returned 0; else the failed call: 1 + its index in the program, or
 * -(1 + its index) among the steppers; *at is then the point of the exchange that failed, or the
 * point k - 1 the steps went from.
 */
long cdpr_master_run(const cdpr_instruction *program, size_t n_program, const cdpr_stepper *steppers,
                     size_t n_steppers, double *row, double *rows, size_t n_columns, double t0, double h,
                     long first, long last, long *at)
{
    for (long k = first; k <= last; k++) {
        if (k > 0) {
            const double t = t0 + (double)(k - 1) * h;
            *at = k - 1;
            for (size_t i = 0; i < n_steppers; i++) {
                if (steppers[i].do_step(steppers[i].component, t, h, 1) != 0) {
                    return -(long)(1 + i);
                }
            }
        }
        *at = k;
        row[0] = t0 + (double)k * h;
        for (size_t i = 0; i < n_program; i++) {
            const cdpr_instruction *p = &program[i];
            switch (p->kind) {
            case CDPR_CALL:
                if (p->access(p->component, p->vrs, p->n, p->destination) != 0) {
                    return (long)(1 + i);
                }
                break;
            case CDPR_COPY_REAL:
                memmove(p->destination, p->source, p->n * sizeof(double));
                break;
            case CDPR_COPY_BOOLEAN:
                memmove(p->destination, p->source, p->n * sizeof(int));
                break;
            default:
                for (size_t j = 0; j < p->n; j++) {
                    ((double *)p->destination)[j] = (double)((const int *)p->source)[j];
                }
                break;
            }
        }
        memcpy(rows + (size_t)k * n_columns, row, n_columns * sizeof(double));
    }
    return 0;
}
