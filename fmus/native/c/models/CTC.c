/* CTC (fmus/controllers/ctc.py): the computed-torque law with the gains Kp, Kd per axis as set. */
#include "computed_torque.h"

static int gains(Instance *c, double *kp, double *kd)
{
    for (int i = 0; i < AXES; i++)
        kp[i] = c->values.v.Kp[i], kd[i] = c->values.v.Kd[i];
    return 0;
}
