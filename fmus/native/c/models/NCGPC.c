/* NCGPC (fmus/controllers/ncgpc.py): the computed-torque law with eq. (28)'s gains from the horizon T,
 * the same on every axis: cdpr.control.ncgpc_gains(T, 2) = (10 / (3 T^2), 10 / (4 T), 1). */
#include <math.h>

#include "computed_torque.h"

#define RELATIVE_DEGREE 2

static int gains(Instance *c, double *kp, double *kd)
{
    const Variables *v = &c->values.v;
    if (v->rho != RELATIVE_DEGREE)
        return native_refuse(c, "rho = %g is not the relative degree of the plant (%d: torques act on the "
                                "acceleration)", v->rho, RELATIVE_DEGREE);
    /* rho! (2 rho + 1) / (T^(rho - j) j! (rho + j + 1)) for j = 0, 1 */
    double k0 = 10.0 / (pow(v->horizon, 2.0) * 1.0 * 3.0), k1 = 10.0 / (pow(v->horizon, 1.0) * 1.0 * 4.0);
    for (int i = 0; i < AXES; i++)
        kp[i] = k0, kd[i] = k1;
    return 0;
}
