/* RigidBodyCDPR (fmus/plant/rigid_body_cdpr.py): a planar rigid end-effector and its winches on n cables,
 * over the pulleys of k passive carriages (their motion an input) or from fixed anchors.
 *
 * Elastic cables: the split plant's kernels (cdpr/rigid_body/kernels.c: cdpr_split_cable_state,
 * cdpr_split_force_rates, cdpr_split_plant_step, RK4 with the carriages moving on from the time their inputs
 * hold at; arrays laid out as its layout.h says). Rigid cables (fixed anchors only): the ports of
 * cdpr.rigid_body.model's rigid-cable equation. The start: the robot file's pose with T0, or with
 * start_at_rest the static equilibrium of (x0, y0, delta0) with T_1 = T_offset (the ports of
 * cdpr.rigid_body.statics). */
#include <math.h>
#include <string.h>

#include "kernels.h"
#include "ports/ports.h"

#define START_TENSION_MAX 1e4     /* N: the start needs only T >= 0; this bound scales the statics' residual check */
#define START_TOLERANCE 1e-9      /* m: carriage start positions farther from the start equilibrium are reported */
#define ELASTIC_STATE SPLIT(STATE_SIZE)(N_CABLES)
#define DETAIL SPLIT(CABLE_STATE_SIZE)(N_CARRIAGES, N_CABLES)
#define CARRIAGE_INPUTS SPLIT(CARRIAGES_SIZE)(N_CARRIAGES)

typedef struct {
    RigidBodyModel model;
    int elastic;
    double plant[PLANT_SIZE];
    double state[ELASTIC_STATE];      /* elastic: pose, rates, alpha, alpha'; rigid: pose, rates */
    double detail[DETAIL];            /* cdpr_split_cable_state's at the outputs last evaluated (elastic) */
} State;

size_t model_state_size(void)
{
    return sizeof(State);
}

static RobotParameters parameters(const Variables *v)
{
    RobotParameters p = {v->g_x, v->g_y, v->m_e, 0.0, v->r_w, NAN, v->I_e, NAN, v->A_x, v->A_y, v->b_x, v->b_y, v->J,
                         v->b_m, NULL, NULL, NULL};
#ifdef VR_EA
    p.EA = v->EA;
#endif
#ifdef VR_c_a
    p.c_a = v->c_a;
#endif
#if N_CARRIAGES > 0
    p.r_p = v->r_p, p.guide_y = v->guide_y, p.v_x = v->v_x, p.v_y = v->v_y;
#endif
    return p;
}

/* x_c..., v_c..., a_c... of the carriage inputs (nothing for fixed anchors) and lag(), how long before the
 * plant's time they held */
static double carriage_motion(const Instance *c, double *carriages)
{
#if N_CARRIAGES > 0
    const Variables *v = &c->values.v;
    for (int k = 0; k < N_CARRIAGES; k++)
        carriages[k] = v->x_c[k], carriages[N_CARRIAGES + k] = v->v_c[k], carriages[2 * N_CARRIAGES + k] = v->a_c[k];
    return c->values.time - v->t_c;
#else
    (void)c, (void)carriages;
    return 0.0;
#endif
}

/* start_equilibrium(): (q0, tensions) at rest in (x0, y0, delta0) with T_1 = T_offset */
static int start_equilibrium(Instance *c, double *q, double *tensions)
{
    const State *s = c->state;
    const Variables *v = &c->values.v;
    const double pose[3] = {v->x0, v->y0, v->delta0};
    RigidBodyModel statics = s->model;
    const double *given = NULL;         /* x_c0: on more than four cables the statics hold the carriages there */
    statics.tension_max = START_TENSION_MAX;
    for (int k = 0; k < N_CARRIAGES; k++)
        statics.travel[k][0] = -INFINITY, statics.travel[k][1] = INFINITY;
#if N_CARRIAGES > 0
    given = v->x_c0;
#endif
    if (static_equilibrium(c, pose, &statics, v->T_offset, NULL, NULL, given, q, tensions))
        return REFUSED;
#if N_CARRIAGES > 0
    for (int k = 0; k < N_CARRIAGES; k++)
        if (fabs(given[k] - q[3 + k]) > START_TOLERANCE)
            native_log(c, fmi2Warning, "the %s carriage starts at x_c0[%d] = %.9g m, but the start equilibrium with "
                                       "T_1 = T_offset = %g N has it at %.9g m: the carriages start off balance",
                       CARRIAGE_NAMES[k], k + 1, given[k], v->T_offset, q[3 + k]);
#endif
    return 0;
}

int model_initialize(Instance *c)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    double travel[CARRIAGE_SLOTS][2], q0[N_Q], tensions[N_CABLES];
    RobotParameters p = parameters(v);
    s->elastic = strcmp(v->cable_model, "elastic") == 0;
    if (N_CARRIAGES > 0 && !s->elastic)
        return native_refuse(c, "cable_model = 'rigid' cannot be split from the carriages: the carriage "
                                "acceleration enters rigid-cable tensions (an algebraic loop through the "
                                "carriage mass); use cable_model = 'elastic' (a robot with carriages needs "
                                "cables.axial_stiffness)");
    q0[0] = v->x0, q0[1] = v->y0, q0[2] = v->delta0;
#if N_CARRIAGES > 0
    for (int k = 0; k < N_CARRIAGES; k++)
        travel[k][0] = travel[k][1] = q0[3 + k] = v->x_c0[k];
#else
    travel[0][0] = travel[0][1] = 0.0;
#endif
    robot_model(&s->model, &p, travel, 0.0, INFINITY);
    for (int i = 0; i < N_CABLES; i++)
        tensions[i] = v->T0[i];
    if (v->start_at_rest && start_equilibrium(c, q0, tensions))
        return REFUSED;
    for (int i = 0; i < ELASTIC_STATE; i++)
        s->state[i] = 0.0;
    if (!s->elastic) {
        double lengths[N_CABLES];
        for (int i = 0; i < N_Q; i++)
            s->state[i] = q0[i];
        return cable_lengths(c, q0, &s->model, lengths) ? REFUSED : 0;     /* in the geometric domain */
    }
    split_plant(&s->model, s->plant);
    for (int i = 0; i < 3; i++)
        s->state[i] = q0[i];
    return pretensioned_joint_angles(c, q0, tensions, &s->model, s->state + SPLIT(STATE_ALPHA)) ? REFUSED : 0;
}

/* carriage_split._evaluate's reasons to refuse the state s seconds into a step, for the kernel that said
 * there is one: the distal anchor on its pulley or behind its run, a cable wound in whole */
static int cable_domain(Instance *c, const double *state, const double *carriages, double s)
{
    const double *plant = ((const State *)c->state)->plant;
    double radius = plant[SPLIT(PLANT_PULLEY_RADIUS)], r = plant[SPLIT(PLANT_DRUM_RADIUS)];
    double x = state[0], y = state[1], delta = state[2];
    if (isinf(delta))
        return native_refuse(c, "math domain error");
    double cosine = cos(delta), sine = sin(delta);
    for (int i = 0; i < N_CABLES; i++) {
        const double *cable = plant + SPLIT(PLANT_CABLES) + SPLIT(CABLE_SIZE) * i;
        int k = (int)cable[SPLIT(CABLE_CARRIAGE)];
        double position = 0.0;            /* a fixed anchor's: its pulley_x is the anchor's x */
#if N_CARRIAGES > 0
        if (k >= 0)
            position = carriages[k] + s * (carriages[N_CARRIAGES + k] + 0.5 * s * carriages[2 * N_CARRIAGES + k]);
#else
        (void)carriages, (void)s, (void)k;
#endif
        double bx = cable[SPLIT(CABLE_DISTAL_X)], by = cable[SPLIT(CABLE_DISTAL_Y)], py = cable[SPLIT(CABLE_PULLEY_Y)];
        double rbx = cosine * bx - sine * by, rby = sine * bx + cosine * by;
        double cx = cable[SPLIT(CABLE_PULLEY_X)] + position, dx = x + rbx - cx, dy = y + rby - py;
        double d2 = dx * dx + dy * dy, tangent2 = d2 - radius * radius;
        if (!(tangent2 > SPLIT(ON_PULLEY)))
            return native_refuse(c, "distal anchor (%.6g, %.6g) m is on the pulley or anchor at (%.6g, %.6g) m", x + rbx,
                                 y + rby, cx, py);
        double tangent = sqrt(tangent2), sdx = cable[SPLIT(CABLE_RUN_DIRECTION)] * dx;
        double ndy = cable[SPLIT(CABLE_RUN_SIDE)] * dy;
        if (radius > 0.0 && atan2(radius * sdx - tangent * ndy, tangent * sdx + radius * ndy) < 0.0)
            return native_refuse(c, "distal anchor (%.6g, %.6g) m is behind the run of its cable onto the pulley at "
                                    "(%.6g, %.6g) m", x + rbx, y + rby, cx, py);
        double unstretched = cable[SPLIT(CABLE_UNSTRETCHED0)] - r * state[SPLIT(STATE_ALPHA) + i];
        if (!(unstretched > 0.0))
            return native_refuse(c, "unstretched cable length %.6g m: the winch wound in the whole cable", unstretched);
    }
    return native_refuse(c, "the cables left the model's domain");
}

static int elastic_outputs(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    double inputs[SPLIT(CABLE_STATE_INPUTS_SIZE)(N_CABLES, N_CARRIAGES)];
    double *carriages = inputs + SPLIT(CABLE_STATE_INPUTS_CARRIAGES)(N_CABLES);
    inputs[SPLIT(CABLE_STATE_INPUTS_LAG)] = carriage_motion(c, carriages);
    for (int i = 0; i < ELASTIC_STATE; i++)
        inputs[SPLIT(CABLE_STATE_INPUTS_STATE) + i] = s->state[i];
    if (cdpr_split_cable_state(s->plant, inputs, s->detail))
        return cable_domain(c, s->state, carriages, inputs[SPLIT(CABLE_STATE_INPUTS_LAG)]);
    for (int i = 0; i < N_CABLES; i++) {
        const double *d = s->detail + SPLIT(CABLE_STATE_CABLES)(N_CARRIAGES) + SPLIT(DETAIL_SIZE) * i;
        v->T[i] = d[SPLIT(DETAIL_TENSION)], v->L[i] = d[SPLIT(DETAIL_LENGTH)], v->slack[i] = v->T[i] == 0.0;
    }
#if N_CARRIAGES > 0
    double rates_inputs[SPLIT(FORCE_RATE_INPUTS_SIZE)(N_CABLES, N_CARRIAGES)];
    for (int i = 0; i < ELASTIC_STATE; i++)
        rates_inputs[SPLIT(FORCE_RATE_INPUTS_STATE) + i] = s->state[i];
    for (int i = 0; i < N_CABLES; i++)
        rates_inputs[SPLIT(FORCE_RATE_INPUTS_TAU)(N_CABLES) + i] = v->tau[i];
    for (int i = 0; i < CARRIAGE_INPUTS; i++)
        rates_inputs[SPLIT(FORCE_RATE_INPUTS_CARRIAGES)(N_CABLES) + i] = carriages[i];
    for (int k = 0; k < N_CARRIAGES; k++)
        v->F_c[k] = s->detail[SPLIT(CABLE_STATE_FORCES) + k];
    cdpr_split_force_rates(s->plant, s->detail, rates_inputs, v->dF_c);
#endif
    return 0;
}

static int rigid_outputs(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    double rows[N_CABLES][N_Q], lengths[N_CABLES], r = s->model.drum_radius;
    if (length_jacobian(c, s->state, &s->model, rows) || cable_lengths(c, s->state, &s->model, lengths))
        return REFUSED;
    for (int i = 0; i < N_CABLES; i++) {
        double rate = 0.0;
        for (int p = 0; p < 3; p++)
            rate += rows[i][p] * s->state[3 + p];
        v->alpha[i] = -lengths[i] / r;
        v->alpha_dot[i] = -rate / r;
    }
    if (rigid_tensions(c, s->state, v->tau, &s->model, v->T))
        return REFUSED;
    for (int i = 0; i < N_CABLES; i++)
        v->L[i] = lengths[i], v->slack[i] = v->T[i] < 0.0;
    return 0;
}

int model_evaluate(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    v->x = s->state[0], v->y = s->state[1], v->delta = s->state[2];
    v->vx = s->state[3], v->vy = s->state[4], v->omega = s->state[5];
    if (!s->elastic)
        return rigid_outputs(c);
    for (int i = 0; i < N_CABLES; i++)
        v->alpha[i] = s->state[SPLIT(STATE_ALPHA) + i], v->alpha_dot[i] = s->state[SPLIT(STATE_ALPHA_DOT)(N_CABLES) + i];
    return elastic_outputs(c);
}

int model_step(Instance *c, double t, double h)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    double next[ELASTIC_STATE];
    fmi2ValueReference published[ELASTIC_STATE] = {VR_x, VR_y, VR_delta, VR_vx, VR_vy, VR_omega};
    (void)t;
    if (!s->elastic) {
        if (rigid_step(c, s->state, v->tau, h, &s->model, next))
            return REFUSED;
        if (native_finite_state(c, next, published, 6))
            return REFUSED;
        for (int i = 0; i < 6; i++)
            s->state[i] = next[i];
        return 0;
    }
    if (native_refresh(c))                     /* the cable state for the inputs stepped with */
        return REFUSED;
    double inputs[SPLIT(STEP_INPUTS_SIZE)(N_CABLES, N_CARRIAGES)];
    inputs[SPLIT(STEP_INPUTS_H)] = h;
    inputs[SPLIT(STEP_INPUTS_LAG)] = carriage_motion(c, inputs + SPLIT(STEP_INPUTS_CARRIAGES)(N_CABLES));
    for (int i = 0; i < ELASTIC_STATE; i++)
        inputs[SPLIT(STEP_INPUTS_STATE) + i] = s->state[i];
    for (int i = 0; i < N_CABLES; i++)
        inputs[SPLIT(STEP_INPUTS_TAU)(N_CABLES) + i] = v->tau[i];
    if (cdpr_split_plant_step(s->plant, inputs, s->detail, next))
        return native_refuse(c, "an RK4 stage from (x, y, delta) = (%.6g m, %.6g m, %.6g rad) left the model's domain "
                                "(a distal anchor on its pulley or behind its run, or a cable wound in whole)",
                             s->state[0], s->state[1], s->state[2]);
    for (int i = 0; i < N_CABLES; i++)
        published[SPLIT(STATE_ALPHA) + i] = VR_alpha + i, published[SPLIT(STATE_ALPHA_DOT)(N_CABLES) + i] = VR_alpha_dot + i;
    if (native_finite_state(c, next, published, ELASTIC_STATE))
        return REFUSED;
    for (int i = 0; i < ELASTIC_STATE; i++)
        s->state[i] = next[i];
    return 0;
}
