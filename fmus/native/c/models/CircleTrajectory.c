/* CircleTrajectory (fmus/trajectory/circle_trajectory.py): paper A's circle at constant angular
 * acceleration (cdpr.trajectory.circle_reference: the kernel cdpr_point_mass_circle); on a point mass also
 * its joint references and the tensions S T = m (a_ref - g) distributed within [T_min, T_max] (the
 * kernel cdpr_point_mass_circle_references), and the shortfall where no tensions within them give that
 * force; on a rigid body the orientation held. */
#include <math.h>

#include "kernels.h"
#include "point_mass.h"

#define IN(field) CDPR_POINT_MASS_CIRCLE_INPUTS_##field        /* cdpr/point_mass/layout.h's */
#define OUT(field) CDPR_POINT_MASS_CIRCLE_OUTPUTS_##field

typedef struct {
    double circle[5];                 /* R, a'', c_x, c_y, a_0 */
#if POINT_MASS
    double model[POINT_MASS_MODEL];   /* the reference's: no winch inertia or damping */
    Distribution distribution;
#endif
} State;

size_t model_state_size(void)
{
    return sizeof(State);
}

int model_initialize(Instance *c)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    s->circle[0] = v->radius, s->circle[1] = v->angular_acceleration, s->circle[2] = v->centre_x;
    s->circle[3] = v->centre_y, s->circle[4] = v->start_angle;
#if POINT_MASS
    double start[6];
    if (native_require_below(c, VR_T_min, VR_T_max))
        return REFUSED;
    point_mass_model(s->model, v->m, v->r, v->A_x, v->A_y, NULL, NULL, v->g_x, v->g_y);
    cdpr_point_mass_circle(0.0, s->circle, start);
    if (point_mass_structure(c, start[0], start[1], s->model, NULL, NULL))        /* in the domain */
        return REFUSED;
    distribution_start(&s->distribution);
#endif
    return 0;
}

int model_evaluate(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
#if POINT_MASS
    double inputs[IN(SIZE)(N_CABLES)], outputs[OUT(SIZE)(N_CABLES)];
    signed char active_set[N_CABLES];
    inputs[IN(T)] = c->values.time;
    for (int i = 0; i < 5; i++)
        inputs[IN(CIRCLE) + i] = s->circle[i];
    for (int i = 0; i < N_CABLES; i++)
        inputs[IN(LOWER) + i] = v->T_min, inputs[IN(UPPER)(N_CABLES) + i] = v->T_max;
    int found = cdpr_point_mass_circle_references(N_CABLES, s->model, inputs, ACTIVE_SETS,
                                                  &s->distribution.sets[0][0], hint_of(&s->distribution), outputs,
                                                  active_set);
    if (found < 0) {
        double reference[6];
        cdpr_point_mass_circle(c->values.time, s->circle, reference);
        return point_mass_domain_error(c, reference[0], reference[1], s->model);
    }
    keep_active_set(&s->distribution, found, active_set);
    const double *reference = outputs + OUT(REFERENCE);
    v->x_ref = reference[0], v->y_ref = reference[1], v->vx_ref = reference[2], v->vy_ref = reference[3];
    v->ax_ref = reference[4], v->ay_ref = reference[5];
    for (int i = 0; i < N_CABLES; i++) {
        v->alpha_ref[i] = outputs[OUT(ALPHA) + i];
        v->alpha_dot_ref[i] = outputs[OUT(ALPHA_DOT)(N_CABLES) + i];
        v->alpha_ddot_ref[i] = outputs[OUT(ALPHA_DDOT)(N_CABLES) + i];
        v->T_ref[i] = outputs[OUT(TENSIONS)(N_CABLES) + i];
    }
    v->shortfall = 0.0;
    return found & SATURATED ? force_shortfall(c, reference, v->T_ref, s->model, &v->shortfall) : 0;
#else
    double reference[6];
    cdpr_point_mass_circle(c->values.time, s->circle, reference);
    v->x_ref = reference[0], v->y_ref = reference[1], v->vx_ref = reference[2], v->vy_ref = reference[3];
    v->ax_ref = reference[4], v->ay_ref = reference[5];
    v->delta_ref = v->orientation;
    return 0;
#endif
}

int model_step(Instance *c, double t, double h)
{
    (void)c, (void)t, (void)h;                  /* a function of time: the plumbing keeps the time */
    return 0;
}
