/* PointMassCDPR (fmus/plant/point_mass_cdpr.py): a point mass on n cables from fixed anchors through
 * winches, RK4 over each communication step with the torques held (the kernel cdpr_point_mass_step),
 * the cable tensions, lengths and motor encoders from one kernel call (cdpr_point_mass_cables). */
#include "kernels.h"
#include "point_mass.h"

typedef struct {
    double model[POINT_MASS_MODEL];
    double state[4];                  /* x, y, vx, vy */
} State;

static const fmi2ValueReference PUBLISHED[4] = {VR_x, VR_y, VR_vx, VR_vy};

size_t model_state_size(void)
{
    return sizeof(State);
}

int model_initialize(Instance *c)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    point_mass_model(s->model, v->m, v->r, v->A_x, v->A_y, v->J, v->C, v->g_x, v->g_y);
    s->state[0] = v->x0, s->state[1] = v->y0, s->state[2] = v->vx0, s->state[3] = v->vy0;
    return point_mass_structure(c, v->x0, v->y0, s->model, NULL, NULL);
}

int model_evaluate(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    double inputs[PM_(CABLE_INPUTS_SIZE)(N_CABLES)], outputs[PM_(CABLE_OUTPUTS_SIZE)(N_CABLES)];
    v->x = s->state[0], v->y = s->state[1], v->vx = s->state[2], v->vy = s->state[3];
    for (int i = 0; i < 4; i++)
        inputs[PM_(CABLE_INPUTS_STATE) + i] = s->state[i];
    for (int i = 0; i < N_CABLES; i++)
        inputs[PM_(CABLE_INPUTS_TAU) + i] = v->tau[i];
    if (cdpr_point_mass_cables(N_CABLES, s->model, inputs, outputs))
        return point_mass_domain_error(c, s->state[0], s->state[1], s->model);
    for (int i = 0; i < N_CABLES; i++) {
        v->T[i] = outputs[PM_(CABLE_OUTPUTS_TENSIONS) + i];
        v->L[i] = outputs[PM_(CABLE_OUTPUTS_LENGTHS)(N_CABLES) + i];
        v->alpha[i] = outputs[PM_(CABLE_OUTPUTS_ALPHA)(N_CABLES) + i];
        v->alpha_dot[i] = outputs[PM_(CABLE_OUTPUTS_ALPHA_DOT)(N_CABLES) + i];
    }
    return 0;
}

int model_step(Instance *c, double t, double h)
{
    State *s = c->state;
    double inputs[PM_(STEP_INPUTS_SIZE)(N_CABLES)], next[4];
    (void)t;
    for (int i = 0; i < 4; i++)
        inputs[PM_(STEP_INPUTS_STATE) + i] = s->state[i];
    for (int i = 0; i < N_CABLES; i++)
        inputs[PM_(STEP_INPUTS_TAU) + i] = c->values.v.tau[i];
    inputs[PM_(STEP_INPUTS_H)(N_CABLES)] = h;
    if (cdpr_point_mass_step(N_CABLES, s->model, inputs, next))
        return native_refuse(c, "an RK4 stage from (x, y) = (%.6g, %.6g) m left the model's domain (the end-effector "
                                "on an anchor, or not finite)", s->state[0], s->state[1]);
    if (native_finite_state(c, next, PUBLISHED, 4))
        return REFUSED;
    for (int i = 0; i < 4; i++)
        s->state[i] = next[i];
    return 0;
}
