/* What the point-mass models share (cdpr/point_mass.py, cdpr/tension_distribution.py): the kernels' model
 * array, the structure matrix with structure_matrix()'s messages, and the active sets of the bounded
 * minimum-norm distribution. */
#ifndef CDPR_NATIVE_POINT_MASS_H
#define CDPR_NATIVE_POINT_MASS_H

#include <math.h>

#include "native.h"
#include "ports/ports.h"

#define POINT_MASS_MODEL (4 + 4 * N_CABLES)     /* doubles of a model: m, r, A_x, A_y, J, C, g_x, g_y */
#define FREE 0
#define LOWER (-1)
#define UPPER 1
/* active_sets(n): (free, lower, upper) with at least two free cables, 3^n - n 2^(n-1) - 2^n of them */
#define POW3(n) (((n) > 0 ? 3 : 1) * ((n) > 1 ? 3 : 1) * ((n) > 2 ? 3 : 1) * ((n) > 3 ? 3 : 1) * ((n) > 4 ? 3 : 1) \
                 * ((n) > 5 ? 3 : 1) * ((n) > 6 ? 3 : 1) * ((n) > 7 ? 3 : 1))
#define ACTIVE_SETS (POW3(N_CABLES) - N_CABLES * (1 << (N_CABLES - 1)) - (1 << N_CABLES))

/* a distribution's warm start: the active set its last call returned (cdpr.native.point_mass's hint) */
typedef struct {
    signed char sets[ACTIVE_SETS][N_CABLES];
    signed char hint[N_CABLES];
    int hinted;                                  /* 0: None, the first call */
} Distribution;

/* the kernels' model of PointMassModel(m, r, A_x, A_y, J, C, (g_x, g_y)); no J, C: zeros */
static inline void point_mass_model(double *model, double m, double r, const double *anchors_x,
                                    const double *anchors_y, const double *inertia, const double *damping,
                                    double gx, double gy)
{
    model[0] = m;
    model[1] = r;
    for (int i = 0; i < N_CABLES; i++) {
        model[2 + i] = anchors_x[i];
        model[2 + N_CABLES + i] = anchors_y[i];
        model[2 + 2 * N_CABLES + i] = inertia ? inertia[i] : 0.0;
        model[2 + 3 * N_CABLES + i] = damping ? damping[i] : 0.0;
    }
    model[2 + 4 * N_CABLES] = gx;
    model[3 + 4 * N_CABLES] = gy;
}

/* structure_matrix(x, y, A_x, A_y): the unit vectors towards the anchors (ux, uy may be NULL), or
 * REFUSED with its message */
static inline int point_mass_structure(Instance *c, double x, double y, const double *model, double *ux, double *uy)
{
    char rx[REPR_CAPACITY], ry[REPR_CAPACITY];
    const double *anchors_x = model + 2, *anchors_y = model + 2 + N_CABLES;
    if (!(isfinite(x) && isfinite(y)))
        return native_refuse(c, "end-effector position (%s, %s) m is not finite", native_repr(x, rx, sizeof rx),
                             native_repr(y, ry, sizeof ry));
    for (int i = 0; i < N_CABLES; i++) {
        double dx = anchors_x[i] - x, dy = anchors_y[i] - y, length = sqrt(dx * dx + dy * dy);
        if (!(length > 1e-9))
            return native_refuse(c, "end-effector at (%.6g, %.6g) m is on anchor (%.6g, %.6g) m", x, y, anchors_x[i],
                                 anchors_y[i]);
        if (ux)
            ux[i] = dx / length, uy[i] = dy / length;
    }
    return 0;
}

/* why a kernel found an end-effector at (x, y) out of the domain: structure_matrix()'s refusal, or that
 * the kernel and the plain-float code disagree (as cdpr.native.point_mass says then) */
static inline int point_mass_domain_error(Instance *c, double x, double y, const double *model)
{
    if (point_mass_structure(c, x, y, model, NULL, NULL))
        return REFUSED;
    return native_refuse(c, "the kernel found the state out of the domain, the plain-float code did not: "
                            "(x, y) = (%.17g, %.17g) m", x, y);
}

/* force_shortfall(reference, tensions, model): |m (X'' - g) - S T| at (x, y, vx, vy, ax, ay) */
static inline int force_shortfall(Instance *c, const double *reference, const double *tensions, const double *model,
                                  double *shortfall)
{
    double ux[N_CABLES], uy[N_CABLES], f1 = 0.0, f2 = 0.0, m = model[0];
    if (point_mass_structure(c, reference[0], reference[1], model, ux, uy))
        return REFUSED;
    for (int i = 0; i < N_CABLES; i++) {
        f1 += ux[i] * tensions[i];
        f2 += uy[i] * tensions[i];
    }
    const double gap[2] = {m * (reference[4] - model[2 + 4 * N_CABLES]) - f1,
                           m * (reference[5] - model[3 + 4 * N_CABLES]) - f2};
    *shortfall = python_hypot(2, gap);
    return 0;
}

/* active_sets(n): for each count of cables at a bound, fewest first, every combination of them
 * (itertools.combinations' order) at every product of (LOWER, UPPER) (itertools.product's order) */
static inline void active_sets(Distribution *d)
{
    int count = 0;
    for (int bound = 0; bound < N_CABLES - 1; bound++) {
        int chosen[N_CABLES];
        for (int i = 0; i < bound; i++)
            chosen[i] = i;
        for (;;) {
            for (int sides = 0; sides < 1 << bound; sides++) {
                for (int i = 0; i < N_CABLES; i++)
                    d->sets[count][i] = FREE;
                for (int i = 0; i < bound; i++)         /* the first cable's side varies slowest */
                    d->sets[count][chosen[i]] = sides >> (bound - 1 - i) & 1 ? UPPER : LOWER;
                count++;
            }
            int i = bound - 1;                          /* the next combination */
            while (i >= 0 && chosen[i] == N_CABLES - bound + i)
                i--;
            if (i < 0)
                break;
            chosen[i]++;
            for (int j = i + 1; j < bound; j++)
                chosen[j] = chosen[j - 1] + 1;
        }
    }
    d->hinted = 0;
}

/* the hint a distribution's kernel takes, and what it keeps after the call (found: bit 1, the hint held) */
static inline const signed char *hint_of(const Distribution *d)
{
    return d->hinted ? d->hint : NULL;
}

static inline void keep_active_set(Distribution *d, int found, const signed char *active_set)
{
    if (!(found & 2))
        for (int i = 0; i < N_CABLES; i++)
            d->hint[i] = active_set[i];
    d->hinted = 1;
}

#endif
