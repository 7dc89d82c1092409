/* BezierTrajectory (fmus/trajectory/bezier_trajectory.py, cdpr/trajectory_generation/plan.py): quintic Bezier
 * segments through waypoints, planned at initialization and read by the kernels cdpr_trajectory_reference
 * and cdpr_trajectory_accelerations at every step.
 *
 * Rigid body (plan_trajectory): the statics of every waypoint and of samples + 1 values of sigma per
 * segment (the ports of cdpr.rigid_body.statics, warm-started), the carriage references, static tensions
 * and joint angles interpolated by not-a-knot splines in sigma. Point mass (plan_point_mass_path): the
 * path only, each waypoint and samples - 1 instants of each segment checked against the tension bounds;
 * the joint references and tensions exact at every step (the kernel cdpr_point_mass_joint_references).
 * The plan is derived from the parameters (native_derived), laid out as the kernels read it; a point
 * mass's has no interpolated quantities. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernels.h"
#include "point_mass.h"

#define MAX_WAYPOINTS 8
#define DIMENSIONS (POINT_MASS ? 2 : 3)            /* (x, y) or (x, y, delta) */
#define QUANTITIES (POINT_MASS ? 0 : N_CARRIAGES + 2 * N_CABLES)   /* interpolated: x_c, T, alpha */
#define CABLE_QUANTITIES (POINT_MASS ? 0 : N_CABLES)
#define CARRIAGE_QUANTITIES (POINT_MASS ? 0 : N_CARRIAGES)
#define PLAN(field) CDPR_TRAJECTORY_PLAN_##field          /* cdpr/trajectory_generation/layout.h's */
#define REF(field) CDPR_TRAJECTORY_REFERENCE_##field
#define ACC(field) CDPR_TRAJECTORY_ACCELERATIONS_##field

typedef struct {
    int segments;
#if POINT_MASS
    double model[POINT_MASS_MODEL];             /* the reference's: no winch inertia or damping */
    Distribution distribution;
#endif
} State;

size_t model_state_size(void)
{
    return sizeof(State);
}

/* trajectory_generation._pose_text */
static const char *pose_text(const double *pose, char *buffer, size_t size)
{
    if (POINT_MASS)
        snprintf(buffer, size, "(x, y) = (%.6g m, %.6g m)", pose[0], pose[1]);
    else
        snprintf(buffer, size, "(x, y, delta) = (%.6g m, %.6g m, %.6g rad)", pose[0], pose[1], pose[2]);
    return buffer;
}

/* the waypoints' poses, waypoint_count of them */
static void waypoints(const Variables *v, double (*poses)[3])
{
    for (int k = 0; k < v->waypoint_count; k++) {
        poses[k][0] = v->waypoint_x[k], poses[k][1] = v->waypoint_y[k], poses[k][2] = 0.0;
#if !POINT_MASS
        poses[k][2] = v->waypoint_delta[k];
#endif
    }
}

/* plan_path(waypoints, durations, start_time) into the plan's header, starts, durations, poses and changes;
 * the plan laid out as the kernels take it (PLAN of cdpr/trajectory_generation/layout.h) */
static double *plan_path(Instance *c, const double (*poses)[3], int intervals)
{
    const Variables *v = &c->values.v;
    State *s = c->state;
    int count = v->waypoint_count - 1;
    for (int k = 0; k < count; k++)
        if (!(v->duration[k] > 0.0)) {
            native_refuse(c, "duration of segment %d (waypoint %d to %d) is %g s; it must be > 0", k + 1, k + 1, k + 2,
                          v->duration[k]);
            return NULL;
        }
    size_t size = PLAN(COEFFICIENTS)((size_t)count) + (size_t)count * intervals * QUANTITIES * 4;
    double *plan = native_derived(c, size);
    if (!plan)
        return NULL;
    plan[PLAN(N_SEGMENTS)] = count, plan[PLAN(INTERVALS)] = intervals;
    plan[PLAN(N_C)] = CARRIAGE_QUANTITIES, plan[PLAN(N)] = CABLE_QUANTITIES;
    double start = v->start_time;
    for (int k = 0; k < count; k++) {
        plan[PLAN(STARTS) + k] = start, plan[PLAN(DURATIONS)(count) + k] = v->duration[k];
        for (int q = 0; q < 3; q++) {
            plan[PLAN(POSES)(count) + 3 * k + q] = poses[k][q];
            plan[PLAN(DELTA_POSES)(count) + 3 * k + q] = poses[k + 1][q] - poses[k][q];
        }
        start += v->duration[k];
    }
    s->segments = count;
    return plan;
}

static int check_samples(Instance *c)
{
    int samples = c->values.v.samples;
    return samples >= 2 ? 0 : native_refuse(c, "samples = %d: at least 2 intervals per segment", samples);
}

#if POINT_MASS
#define JOINT(field) CDPR_POINT_MASS_JOINT_INPUTS_##field
#define OUT(field) CDPR_POINT_MASS_CIRCLE_OUTPUTS_##field

/* joint_references(reference, model, [T_min] n, [T_max] n, hint) on the kernel: `outputs` (CIRCLE_OUTPUTS)
 * of the reference (x, y, vx, vy, ax, ay); returns as the kernel */
static int joint_references(Instance *c, const double *reference, const signed char *hint, double *outputs,
                            signed char *active_set)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    double inputs[JOINT(SIZE)(N_CABLES)];
    for (int i = 0; i < 6; i++)
        inputs[JOINT(REFERENCE) + i] = reference[i];
    for (int i = 0; i < N_CABLES; i++)
        inputs[JOINT(LOWER) + i] = v->T_min, inputs[JOINT(UPPER)(N_CABLES) + i] = v->T_max;
    return cdpr_point_mass_joint_references(N_CABLES, s->model, inputs, ACTIVE_SETS, &s->distribution.sets[0][0],
                                            hint, outputs, active_set);
}

/* _unheld(reference, model, T_min, T_max): 1 with the reason no tensions within the bounds give the force
 * the reference (x, y, vx, vy, ax, ay) needs, 0 when some do */
static int unheld(Instance *c, const double *reference, char *reason, size_t size)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    double outputs[OUT(SIZE)(N_CABLES)], shortfall;
    signed char active_set[N_CABLES];
    int found = joint_references(c, reference, NULL, outputs, active_set);
    if (found < 0) {
        point_mass_domain_error(c, reference[0], reference[1], s->model);
        snprintf(reason, size, "%s", c->reason);
        return 1;
    }
    if (!(found & SATURATED))
        return 0;
    if (force_shortfall(c, reference, outputs + OUT(TENSIONS)(N_CABLES), s->model, &shortfall))
        return REFUSED;
    double m = PM_MASS(s->model), gx = PM_GRAVITY(s->model, 0), gy = PM_GRAVITY(s->model, 1);
    snprintf(reason, size, "no tensions within [%g, %g] N give m (a - g) = (%.6g, %.6g) N there, short by %.4g N",
             v->T_min, v->T_max, m * (reference[4] - gx), m * (reference[5] - gy), shortfall);
    return 1;
}

/* plan_point_mass_path(waypoints, durations, model, T_min, T_max, samples, start_time) */
static int plan(Instance *c, const double (*poses)[3])
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    char reason[REASON_CAPACITY], text[128], where[REASON_CAPACITY + 256];
    if (native_require_below(c, VR_T_min, VR_T_max))
        return REFUSED;
    point_mass_model(s->model, v->m, v->r, v->A_x, v->A_y, NULL, NULL, v->g_x, v->g_y);
    distribution_start(&s->distribution);
    double *plan = plan_path(c, poses, 1);
    if (!plan || check_samples(c))
        return REFUSED;
    for (int k = 0; k < v->waypoint_count; k++) {
        const double rest[6] = {poses[k][0], poses[k][1], 0.0, 0.0, 0.0, 0.0};
        int status = unheld(c, rest, reason, sizeof reason);
        if (status < 0)
            return status;
        if (status)
            return native_refuse(c, "waypoint %d %s is outside the workspace: %s", k + 1,
                                 pose_text(poses[k], text, sizeof text), reason);
    }
    for (int k = 0; k < s->segments; k++)
        for (int i = 1; i < v->samples; i++) {
            double t = plan[PLAN(STARTS) + k] + plan[PLAN(DURATIONS)(s->segments) + k] * i / v->samples;
            double out[REF(SIZE)(0, 0)], acceleration[ACC(SIZE)(0)];
            if (cdpr_trajectory_reference(plan, t, out) || cdpr_trajectory_accelerations(plan, t, acceleration))
                return point_mass_domain_error(c, NAN, NAN, s->model);
            const double reference[6] = {out[REF(POSE)], out[REF(POSE) + 1], out[REF(POSE_RATE)], out[REF(POSE_RATE) + 1],
                                         acceleration[ACC(POSE)], acceleration[ACC(POSE) + 1]};
            int status = unheld(c, reference, reason, sizeof reason);
            if (status <= 0) {
                if (status < 0)
                    return status;
                continue;
            }
            snprintf(where, sizeof where, "at t = %.6g s (tau = %.4g), %s: %s", t, (double)i / v->samples,
                     pose_text(out, text, sizeof text), reason);
            const double rest[6] = {out[REF(POSE)], out[REF(POSE) + 1], 0.0, 0.0, 0.0, 0.0};
            if ((status = unheld(c, rest, reason, sizeof reason)) < 0)
                return status;
            if (status)
                return native_refuse(c, "the path from waypoint %d to %d leaves the workspace %s", k + 1, k + 2, where);
            return native_refuse(c, "the path from waypoint %d to %d is too fast for the tension bounds %s; at rest "
                                    "they hold it there: a longer duration of segment %d lowers the acceleration",
                                 k + 1, k + 2, where, k + 1);
        }
    return 0;
}
#else
/* what follows the first ": " of a message (str(exc).split(": ", 1)[1]) */
static const char *after_colon(const char *message)
{
    const char *colon = strstr(message, ": ");
    return colon ? colon + 2 : "";
}

/* trajectory_generation._statics(pose, model, tension_fixed, elastic, guess): the equilibrium (q and
 * tensions, the next guess) and the row of carriage positions, tensions and joint angles */
static int statics(Instance *c, const double *pose, const RigidBodyModel *model, int elastic, int guessed,
                   double *q, double *tensions, double *row)
{
    const Variables *v = &c->values.v;
    double found_q[N_Q], found_tensions[N_CABLES], lengths[N_CABLES];
    int status = static_equilibrium(c, pose, model, v->T_offset, guessed ? q : NULL, tensions, NULL, found_q,
                                    found_tensions);
    if (status)
        return status;
    memcpy(q, found_q, sizeof found_q);
    memcpy(tensions, found_tensions, sizeof found_tensions);
    for (int k = 0; k < N_CARRIAGES; k++)
        row[k] = q[3 + k];
    for (int i = 0; i < N_CABLES; i++)
        row[N_CARRIAGES + i] = tensions[i];
    double *angles = row + N_CARRIAGES + N_CABLES;
    if (elastic)
        return pretensioned_joint_angles(c, q, tensions, model, angles) ? REFUSED : 0;
    if (cable_lengths(c, q, model, lengths))                /* joint_angles(q, zeros, model) */
        return REFUSED;
    for (int i = 0; i < N_CABLES; i++)
        angles[i] = (0.0 - lengths[i]) / model->drum_radius;
    return 0;
}

/* plan_trajectory(waypoints, durations, model, T_offset, elastic, samples, start_time) */
static int plan(Instance *c, const double (*poses)[3])
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    RigidBodyModel model;
    char text[128], reason[REASON_CAPACITY];
    double travel[CARRIAGE_SLOTS][2] = {{0.0, 0.0}}, q[N_Q], tensions[N_CABLES], row[CARRIAGE_SLOTS + 2 * N_CABLES];
    if (native_require_below(c, VR_T_min, VR_T_max))
        return REFUSED;
    RobotParameters p = {v->g_x, v->g_y, v->m_e, 0.0, v->r_w, NAN, NAN, NAN, v->A_x, v->A_y, v->b_x, v->b_y, NULL,
                         NULL, NULL, NULL, NULL};
#ifdef VR_EA
    p.EA = v->EA;
#endif
#if N_CARRIAGES > 0
    p.r_p = v->r_p, p.guide_y = v->guide_y, p.v_x = v->v_x, p.v_y = v->v_y;
    for (int k = 0; k < N_CARRIAGES; k++)
        travel[k][0] = v->x_min[k], travel[k][1] = v->x_max[k];
#endif
    robot_model(&model, &p, travel, v->T_min, v->T_max);
    int elastic = strcmp(v->cable_model, "elastic") == 0, status, samples = v->samples;
    if (check_samples(c))
        return REFUSED;
    double *plan = plan_path(c, poses, samples);
    if (!plan)
        return REFUSED;
    for (int k = 0; k < v->waypoint_count; k++)
        if ((status = statics(c, poses[k], &model, elastic, 0, q, tensions, row))) {
            if (status != PORT_STATICS)
                return status;
            snprintf(reason, sizeof reason, "%s", after_colon(c->reason));
            return native_refuse(c, "waypoint %d %s is outside the workspace: %s", k + 1,
                                 pose_text(poses[k], text, sizeof text), reason);
        }
    /* the rows of every sigma of a segment, then their splines into the plan */
    double *sigmas = malloc(sizeof(double) * (size_t)(samples + 1) * (1 + QUANTITIES));
    if (!sigmas)
        return native_refuse(c, "out of memory for %d samples", samples);
    double *rows = sigmas + samples + 1, step = 1.0 / samples;        /* linspace(samples + 1) */
    for (int i = 0; i < samples; i++)
        sigmas[i] = i * step;
    sigmas[samples] = 1.0;
    int guessed = 0;
    status = 0;
    for (int k = 0; k < s->segments && !status; k++) {
        const double *start = plan + PLAN(POSES)(s->segments) + 3 * k;
        const double *change = plan + PLAN(DELTA_POSES)(s->segments) + 3 * k;
        for (int i = 0; i <= samples && !status; i++) {
            double pose[3];
            for (int d = 0; d < 3; d++)
                pose[d] = start[d] + sigmas[i] * change[d];
            status = statics(c, pose, &model, elastic, guessed, q, tensions, rows + (size_t)i * QUANTITIES);
            guessed = 1;
            if (status == PORT_STATICS) {
                snprintf(reason, sizeof reason, "%s", after_colon(c->reason));
                status = native_refuse(c, "the path from waypoint %d to %d leaves the workspace at sigma = %.4g, %s: %s",
                                       k + 1, k + 2, sigmas[i], pose_text(pose, text, sizeof text), reason);
            }
        }
        if (!status)
            status = not_a_knot_spline(c, samples + 1, QUANTITIES, sigmas, rows,
                                       plan + PLAN(COEFFICIENTS)(s->segments) + (size_t)k * samples * QUANTITIES * 4);
    }
    free(sigmas);
    return status ? REFUSED : 0;
}
#endif

int model_initialize(Instance *c)
{
    const Variables *v = &c->values.v;
    double poses[MAX_WAYPOINTS][3];
    if (!(2 <= v->waypoint_count && v->waypoint_count <= MAX_WAYPOINTS))
        return native_refuse(c, "waypoint_count = %d: between 2 and %d waypoints", v->waypoint_count, MAX_WAYPOINTS);
    waypoints(v, poses);
    return plan(c, (const double (*)[3])poses);
}

int model_evaluate(Instance *c)
{
    Variables *v = &c->values.v;
    const double *plan = c->derived;
    double out[REF(SIZE)(CARRIAGE_QUANTITIES, CABLE_QUANTITIES)], acceleration[ACC(SIZE)(CABLE_QUANTITIES)];
    if (cdpr_trajectory_reference(plan, c->values.time, out)
        || cdpr_trajectory_accelerations(plan, c->values.time, acceleration))
#if POINT_MASS
        return point_mass_domain_error(c, NAN, NAN, ((State *)c->state)->model);
#else
        return native_refuse(c, "cannot convert float NaN to integer");    /* int() of the time's sigma */
#endif
    v->x_ref = out[REF(POSE)], v->y_ref = out[REF(POSE) + 1];
    v->vx_ref = out[REF(POSE_RATE)], v->vy_ref = out[REF(POSE_RATE) + 1];
    v->ax_ref = acceleration[ACC(POSE)], v->ay_ref = acceleration[ACC(POSE) + 1];
#if POINT_MASS
    State *s = c->state;
    double outputs[OUT(SIZE)(N_CABLES)];
    signed char active_set[N_CABLES];
    const double reference[6] = {v->x_ref, v->y_ref, v->vx_ref, v->vy_ref, v->ax_ref, v->ay_ref};
    int found = joint_references(c, reference, hint_of(&s->distribution), outputs, active_set);
    if (found < 0)
        return point_mass_domain_error(c, v->x_ref, v->y_ref, s->model);
    keep_active_set(&s->distribution, found, active_set);
    for (int i = 0; i < N_CABLES; i++) {
        v->alpha_ref[i] = outputs[OUT(ALPHA) + i], v->alpha_dot_ref[i] = outputs[OUT(ALPHA_DOT)(N_CABLES) + i];
        v->alpha_ddot_ref[i] = outputs[OUT(ALPHA_DDOT)(N_CABLES) + i];
        v->T_ref[i] = outputs[OUT(TENSIONS)(N_CABLES) + i];
    }
    v->shortfall = 0.0;
    return found & SATURATED ? force_shortfall(c, reference, v->T_ref, s->model, &v->shortfall) : 0;
#else
    v->delta_ref = out[REF(POSE) + 2], v->omega_ref = out[REF(POSE_RATE) + 2];
    v->omega_dot_ref = acceleration[ACC(POSE) + 2];
#if N_CARRIAGES > 0
    for (int k = 0; k < N_CARRIAGES; k++)
        v->x_c_ref[k] = out[REF(CARRIAGES) + k];
#endif
    for (int i = 0; i < N_CABLES; i++) {
        v->T_ref[i] = out[REF(TENSIONS)(N_CARRIAGES) + i];
        v->alpha_ref[i] = out[REF(ALPHA)(N_CARRIAGES, N_CABLES) + i];
        v->alpha_dot_ref[i] = out[REF(ALPHA_RATE)(N_CARRIAGES, N_CABLES) + i];
        v->alpha_ddot_ref[i] = acceleration[ACC(ALPHA) + i];
    }
    return 0;
#endif
}

int model_step(Instance *c, double t, double h)
{
    (void)c, (void)t, (void)h;                  /* a function of time and the plan: the plumbing keeps the time */
    return 0;
}
