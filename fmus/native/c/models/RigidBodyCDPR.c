/* RigidBodyCDPR (fmus/plant/rigid_body_cdpr.py): a planar rigid end-effector and its winches on n cables,
 * over the pulleys of k passive carriages (their motion an input) or from fixed anchors.
 *
 * Elastic cables: the split plant's kernels (cdpr_cable_state, cdpr_force_rates, cdpr_plant_step, RK4 with
 * the carriages moving on from the time their inputs hold at). Rigid cables (fixed anchors only): the
 * ports of cdpr.carriage's rigid-cable equation. The start: the robot file's pose with T0, or with
 * start_at_rest the static equilibrium of (x0, y0, delta0) with T_1 = T_offset (the ports of cdpr.statics). */
#include <math.h>
#include <string.h>

#include "kernels.h"
#include "ports/ports.h"

#define START_TENSION_MAX 1e4     /* N: the start needs only T >= 0; this bound scales the statics' residual check */
#define START_TOLERANCE 1e-9      /* m: carriage start positions farther from the start equilibrium are reported */
#define ELASTIC_STATE (6 + 2 * N_CABLES)
#define DETAIL (3 + N_CARRIAGES + 13 * N_CABLES)
#define CARRIAGE_INPUTS (3 * N_CARRIAGES)

typedef struct {
    CarriageModel model;
    int elastic;
    double plant[PLANT_SIZE];
    double state[ELASTIC_STATE];      /* elastic: pose, rates, alpha, alpha'; rigid: pose, rates */
    double detail[DETAIL];            /* cdpr_cable_state's at the outputs last evaluated (elastic) */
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
    CarriageModel statics = s->model;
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
    return pretensioned_joint_angles(c, q0, tensions, &s->model, s->state + 6) ? REFUSED : 0;
}

/* carriage_split._evaluate's reasons to refuse the state s seconds into a step, for the kernel that said
 * there is one: the distal anchor on its pulley or behind its run, a cable wound in whole */
static int cable_domain(Instance *c, const double *state, const double *carriages, double s)
{
    const double *plant = ((const State *)c->state)->plant;
    double radius = plant[6], r = plant[7], x = state[0], y = state[1], delta = state[2];
    if (isinf(delta))
        return native_refuse(c, "math domain error");
    double cosine = cos(delta), sine = sin(delta);
    for (int i = 0; i < N_CABLES; i++) {
        const double *cable = plant + 10 + 11 * i;
        int k = (int)cable[0];
        double position = 0.0;            /* a fixed anchor's: its pulley_x is the anchor's x */
#if N_CARRIAGES > 0
        if (k >= 0)
            position = carriages[k] + s * (carriages[N_CARRIAGES + k] + 0.5 * s * carriages[2 * N_CARRIAGES + k]);
#else
        (void)carriages, (void)s, (void)k;
#endif
        double rbx = cosine * cable[6] - sine * cable[7], rby = sine * cable[6] + cosine * cable[7];
        double cx = cable[1] + position, dx = x + rbx - cx, dy = y + rby - cable[2];
        double d2 = dx * dx + dy * dy, tangent2 = d2 - radius * radius;
        if (!(tangent2 > 1e-18))
            return native_refuse(c, "distal anchor (%.6g, %.6g) m is on the pulley or anchor at (%.6g, %.6g) m", x + rbx,
                                 y + rby, cx, cable[2]);
        double tangent = sqrt(tangent2), sdx = cable[4] * dx, ndy = cable[5] * dy;
        if (radius > 0.0 && atan2(radius * sdx - tangent * ndy, tangent * sdx + radius * ndy) < 0.0)
            return native_refuse(c, "distal anchor (%.6g, %.6g) m is behind the run of its cable onto the pulley at "
                                    "(%.6g, %.6g) m", x + rbx, y + rby, cx, cable[2]);
        double unstretched = cable[8] - r * state[6 + i];
        if (!(unstretched > 0.0))
            return native_refuse(c, "unstretched cable length %.6g m: the winch wound in the whole cable", unstretched);
    }
    return native_refuse(c, "the cables left the model's domain");
}

static int elastic_outputs(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    double inputs[1 + ELASTIC_STATE + CARRIAGE_INPUTS], *carriages = inputs + 1 + ELASTIC_STATE;
    inputs[0] = carriage_motion(c, carriages);
    for (int i = 0; i < ELASTIC_STATE; i++)
        inputs[1 + i] = s->state[i];
    if (cdpr_cable_state(s->plant, inputs, s->detail))
        return cable_domain(c, s->state, carriages, inputs[0]);
    for (int i = 0; i < N_CABLES; i++) {
        const double *d = s->detail + 3 + N_CARRIAGES + 13 * i;
        v->T[i] = d[0], v->L[i] = d[12], v->slack[i] = d[0] == 0.0;
    }
#if N_CARRIAGES > 0
    double rates_inputs[ELASTIC_STATE + N_CABLES + CARRIAGE_INPUTS];
    for (int i = 0; i < ELASTIC_STATE; i++)
        rates_inputs[i] = s->state[i];
    for (int i = 0; i < N_CABLES; i++)
        rates_inputs[ELASTIC_STATE + i] = v->tau[i];
    for (int i = 0; i < CARRIAGE_INPUTS; i++)
        rates_inputs[ELASTIC_STATE + N_CABLES + i] = carriages[i];
    for (int k = 0; k < N_CARRIAGES; k++)
        v->F_c[k] = s->detail[3 + k];
    cdpr_force_rates(s->plant, s->detail, rates_inputs, v->dF_c);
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
        v->alpha[i] = s->state[6 + i], v->alpha_dot[i] = s->state[6 + N_CABLES + i];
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
    double inputs[2 + ELASTIC_STATE + N_CABLES + CARRIAGE_INPUTS];
    inputs[0] = h;
    inputs[1] = carriage_motion(c, inputs + 2 + ELASTIC_STATE + N_CABLES);
    for (int i = 0; i < ELASTIC_STATE; i++)
        inputs[2 + i] = s->state[i];
    for (int i = 0; i < N_CABLES; i++)
        inputs[2 + ELASTIC_STATE + i] = v->tau[i];
    if (cdpr_plant_step(s->plant, inputs, s->detail, next))
        return native_refuse(c, "an RK4 stage from (x, y, delta) = (%.6g m, %.6g m, %.6g rad) left the model's domain "
                                "(a distal anchor on its pulley or behind its run, or a cable wound in whole)",
                             s->state[0], s->state[1], s->state[2]);
    for (int i = 0; i < N_CABLES; i++)
        published[6 + i] = VR_alpha + i, published[6 + N_CABLES + i] = VR_alpha_dot + i;
    if (native_finite_state(c, next, published, ELASTIC_STATE))
        return REFUSED;
    for (int i = 0; i < ELASTIC_STATE; i++)
        s->state[i] = next[i];
    return 0;
}
