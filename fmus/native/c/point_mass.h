/* What the point-mass models share (cdpr/point_mass.py): the kernels' model array and the domain of the
 * structure matrix, with structure_matrix()'s messages. */
#ifndef CDPR_NATIVE_POINT_MASS_H
#define CDPR_NATIVE_POINT_MASS_H

#include <math.h>

#include "native.h"

#define POINT_MASS_MODEL (4 + 4 * N_CABLES)     /* doubles of a model: m, r, A_x, A_y, J, C, g_x, g_y */

/* the kernels' model of PointMassModel(m, r, A_x, A_y, J, C, (g_x, g_y)) */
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

/* structure_matrix()'s refusal of an end-effector at (x, y): REFUSED with its message, or 0 */
static inline int point_mass_domain(Instance *c, double x, double y, const double *model)
{
    char rx[REPR_CAPACITY], ry[REPR_CAPACITY];
    const double *anchors_x = model + 2, *anchors_y = model + 2 + N_CABLES;
    if (!(isfinite(x) && isfinite(y)))
        return native_refuse(c, "end-effector position (%s, %s) m is not finite", native_repr(x, rx, sizeof rx),
                             native_repr(y, ry, sizeof ry));
    for (int i = 0; i < N_CABLES; i++) {
        double dx = anchors_x[i] - x, dy = anchors_y[i] - y;
        if (!(sqrt(dx * dx + dy * dy) > 1e-9))
            return native_refuse(c, "end-effector at (%.6g, %.6g) m is on anchor (%.6g, %.6g) m", x, y, anchors_x[i],
                                 anchors_y[i]);
    }
    return 0;
}

#endif
