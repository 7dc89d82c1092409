/* The computed-torque law NCGPC and CTC share (fmus/computed_torque.py), on the point mass: the virtual
 * force F_V = M_eq (X_r'' + Kd e' + Kp e) + N of the nominal model, distributed over the motor torques
 * within [tau_min, tau_max] (the kernel cdpr_point_mass_torques). A model file defines gains() and
 * includes this file. */
#ifndef CDPR_NATIVE_COMPUTED_TORQUE_H
#define CDPR_NATIVE_COMPUTED_TORQUE_H

#include <stdio.h>

#include "kernels.h"
#include "point_mass.h"

#if !POINT_MASS
#error "the computed-torque law on a rigid body has no native form yet"
#endif

typedef struct {
    double kp[2], kd[2];
    double model[POINT_MASS_MODEL];
    Distribution distribution;
} State;

/* the model's gains per axis (1/s2, 1/s), or REFUSED */
static int gains(Instance *c, double *kp, double *kd);

size_t model_state_size(void)
{
    return sizeof(State);
}

int model_initialize(Instance *c)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    if (gains(c, s->kp, s->kd) || native_require_below(c, VR_tau_min, VR_tau_max))
        return REFUSED;
    point_mass_model(s->model, v->m, v->r, v->A_x, v->A_y, v->J, v->C, v->g_x, v->g_y);
    active_sets(&s->distribution);
    return 0;
}

int model_evaluate(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    static const fmi2ValueReference MEASURED[10] = {VR_x, VR_y, VR_vx, VR_vy, VR_x_ref, VR_y_ref, VR_vx_ref,
                                                    VR_vy_ref, VR_ax_ref, VR_ay_ref};
    double inputs[14 + 2 * N_CABLES], outputs[2 + N_CABLES];
    signed char active_set[N_CABLES];
    char repr[REPR_CAPACITY], other[REPR_CAPACITY];
    const double measured[10] = {v->x, v->y, v->vx, v->vy, v->x_ref, v->y_ref, v->vx_ref, v->vy_ref, v->ax_ref,
                                 v->ay_ref};
    for (int i = 0; i < 10; i++) {
        if (!isfinite(measured[i]))
            return native_refuse(c, "input %s = %s is not finite", VARIABLES[MEASURED[i]].name,
                                 native_repr(measured[i], repr, sizeof repr));
        inputs[i] = measured[i];
    }
    inputs[10] = s->kp[0], inputs[11] = s->kp[1], inputs[12] = s->kd[0], inputs[13] = s->kd[1];
    for (int i = 0; i < N_CABLES; i++)
        inputs[14 + i] = v->tau_min, inputs[14 + N_CABLES + i] = v->tau_max;
    int found = cdpr_point_mass_torques(N_CABLES, s->model, inputs, ACTIVE_SETS, &s->distribution.sets[0][0],
                                        hint_of(&s->distribution), outputs, active_set);
    if (found < 0)
        return point_mass_structure(c, v->x, v->y, s->model, NULL, NULL);
    keep_active_set(&s->distribution, found, active_set);
    if (!isfinite(0.0 + outputs[0] + outputs[1]))      /* math.isfinite(sum(force)): an overflowing sum too */
        return native_refuse(c, "virtual force F_V = (%s, %s) is not finite", native_repr(outputs[0], repr, sizeof repr),
                             native_repr(outputs[1], other, sizeof other));
    for (int i = 0; i < N_CABLES; i++)
        v->tau[i] = outputs[2 + i];
    v->Fv[0] = outputs[0], v->Fv[1] = outputs[1];
    v->saturated = found & 1;
    return 0;
}

int model_step(Instance *c, double t, double h)
{
    (void)c, (void)t, (void)h;                  /* a static law: the outputs follow the inputs */
    return 0;
}

#endif
