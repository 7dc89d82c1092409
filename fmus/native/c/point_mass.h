/* What the point-mass models share (cdpr/point_mass/): the kernels' model array (layout.h's MODEL), the
 * structure matrix with structure_matrix()'s messages, force_shortfall(). */
#ifndef CDPR_NATIVE_POINT_MASS_H
#define CDPR_NATIVE_POINT_MASS_H

#include <math.h>

#include "distribution.h"
#include "kernels.h"
#include "native.h"
#include "ports/ports.h"

#define POINT_MASS_MODEL CDPR_POINT_MASS_MODEL_SIZE(N_CABLES)     /* doubles of a kernels' model */
#define PM(field) CDPR_POINT_MASS_MODEL_##field
#define PM_(name) CDPR_POINT_MASS_##name                    /* cdpr/point_mass/layout.h's */
#define PM_MASS(model) (model)[PM(MASS)]
#define PM_GRAVITY(model, axis) (model)[PM(GRAVITY)(N_CABLES) + (axis)]

/* the kernels' model of PointMassModel(m, r, A_x, A_y, J, C, (g_x, g_y)); no J, C: zeros */
static inline void point_mass_model(double *model, double m, double r, const double *anchors_x,
                                    const double *anchors_y, const double *inertia, const double *damping,
                                    double gx, double gy)
{
    model[PM(MASS)] = m;
    model[PM(DRUM_RADIUS)] = r;
    for (int i = 0; i < N_CABLES; i++) {
        model[PM(ANCHORS_X) + i] = anchors_x[i];
        model[PM(ANCHORS_Y)(N_CABLES) + i] = anchors_y[i];
        model[PM(INERTIA)(N_CABLES) + i] = inertia ? inertia[i] : 0.0;
        model[PM(DAMPING)(N_CABLES) + i] = damping ? damping[i] : 0.0;
    }
    model[PM(GRAVITY)(N_CABLES)] = gx;
    model[PM(GRAVITY)(N_CABLES) + 1] = gy;
}

/* structure_matrix(x, y, A_x, A_y): the unit vectors towards the anchors (ux, uy may be NULL), or
 * REFUSED with its message */
static inline int point_mass_structure(Instance *c, double x, double y, const double *model, double *ux, double *uy)
{
    char rx[REPR_CAPACITY], ry[REPR_CAPACITY];
    const double *anchors_x = model + PM(ANCHORS_X), *anchors_y = model + PM(ANCHORS_Y)(N_CABLES);
    if (!(isfinite(x) && isfinite(y)))
        return native_refuse(c, "end-effector position (%s, %s) m is not finite", native_repr(x, rx, sizeof rx),
                             native_repr(y, ry, sizeof ry));
    for (int i = 0; i < N_CABLES; i++) {
        double dx = anchors_x[i] - x, dy = anchors_y[i] - y, length = sqrt(dx * dx + dy * dy);
        if (!(length > CDPR_POINT_MASS_ON_ANCHOR))
            return native_refuse(c, "end-effector at (%.6g, %.6g) m is on anchor (%.6g, %.6g) m", x, y, anchors_x[i],
                                 anchors_y[i]);
        if (ux)
            ux[i] = dx / length, uy[i] = dy / length;
    }
    return 0;
}

/* why a kernel found an end-effector at (x, y) out of the domain: structure_matrix()'s refusal, or that
 * the kernel and the plain-float code disagree (as cdpr.native.raise_as_plain says then) */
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
    double ux[N_CABLES], uy[N_CABLES], f1 = 0.0, f2 = 0.0, m = PM_MASS(model);
    if (point_mass_structure(c, reference[0], reference[1], model, ux, uy))
        return REFUSED;
    for (int i = 0; i < N_CABLES; i++) {
        f1 += ux[i] * tensions[i];
        f2 += uy[i] * tensions[i];
    }
    const double gap[2] = {m * (reference[4] - PM_GRAVITY(model, 0)) - f1, m * (reference[5] - PM_GRAVITY(model, 1)) - f2};
    *shortfall = python_hypot(2, gap);
    return 0;
}

#endif
