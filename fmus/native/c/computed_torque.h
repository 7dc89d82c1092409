/* The computed-torque law NCGPC and CTC share (fmus/computed_torque.py): a = X_r'' + Kd e' + Kp e on the
 * nominal model; on the point mass the virtual force F_V = M_eq a + N distributed over the motor torques
 * within [tau_min, tau_max] (the kernel cdpr_point_mass_torques), on the rigid body the wrench
 * W = M_e a - W_g distributed over the tensions T_set within [T_min, T_max] by the tension solver and the
 * torques that deliver them (the ports of cdpr.rigid_body.control.rigid_body_torques and cdpr.tension_distribution.solvers). A
 * model file defines gains() and includes this file. */
#ifndef CDPR_NATIVE_COMPUTED_TORQUE_H
#define CDPR_NATIVE_COMPUTED_TORQUE_H

#include <stdio.h>

#include "kernels.h"
#include "point_mass.h"
#include "ports/ports.h"

#define AXES (POINT_MASS ? 2 : 3)
#define STATES (2 * AXES)                    /* measured pose and its rate */
#define REFERENCES (3 * AXES)                /* pose, rate, acceleration */
#define CARRIAGE_POSITIONS (POINT_MASS ? 0 : N_CARRIAGES)
#define MEASURED (STATES + REFERENCES + CARRIAGE_POSITIONS)

typedef struct {
    double kp[AXES], kd[AXES];
#if POINT_MASS
    double model[POINT_MASS_MODEL];
    Distribution distribution;
#else
    RigidBodyModel model;
    signed char qp_sets[ACTIVE_SETS_3][N_CABLES];     /* active_sets(n, 3), for tension_solver = "qp" */
#endif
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
    if (gains(c, s->kp, s->kd))
        return REFUSED;
#if POINT_MASS
    if (native_require_below(c, VR_tau_min, VR_tau_max))
        return REFUSED;
    point_mass_model(s->model, v->m, v->r, v->A_x, v->A_y, v->J, v->C, v->g_x, v->g_y);
    distribution_start(&s->distribution);
#else
    double travel[CARRIAGE_SLOTS][2] = {{0.0, 0.0}};
    if (native_require_below(c, VR_T_min, VR_T_max))
        return REFUSED;
    RobotParameters p = {v->g_x, v->g_y, v->m_e, 0.0, v->r_w, NAN, v->I_e, NAN, v->A_x, v->A_y, v->b_x, v->b_y, v->J,
                         v->b_m, NULL, NULL, NULL};
#if N_CARRIAGES > 0
    p.r_p = v->r_p, p.guide_y = v->guide_y, p.v_x = v->v_x, p.v_y = v->v_y;
    for (int k = 0; k < N_CARRIAGES; k++)
        travel[k][0] = v->x_min[k], travel[k][1] = v->x_max[k];
#endif
    robot_model(&s->model, &p, travel, v->T_min, v->T_max);
    active_sets(3, s->qp_sets);
#endif
    return 0;
}

/* the measured state, the reference and the carriages (point mass: x, y, vx, vy; rigid body: x, y, delta,
 * vx, vy, omega; then the reference's pose, rate, acceleration; then x_c...), refused unless finite */
static int measured(Instance *c, double *values)
{
#if POINT_MASS
    static const fmi2ValueReference NAMES[MEASURED] = {VR_x, VR_y, VR_vx, VR_vy, VR_x_ref, VR_y_ref, VR_vx_ref,
                                                       VR_vy_ref, VR_ax_ref, VR_ay_ref};
#else
    fmi2ValueReference NAMES[MEASURED] = {VR_x, VR_y, VR_delta, VR_vx, VR_vy, VR_omega, VR_x_ref, VR_y_ref,
                                          VR_delta_ref, VR_vx_ref, VR_vy_ref, VR_omega_ref, VR_ax_ref, VR_ay_ref,
                                          VR_omega_dot_ref};
#if N_CARRIAGES > 0
    for (int k = 0; k < N_CARRIAGES; k++)
        NAMES[STATES + REFERENCES + k] = VR_x_c + k;
#endif
#endif
    char repr[REPR_CAPACITY];
    for (int i = 0; i < MEASURED; i++) {
        values[i] = *(const double *)((const char *)&c->values.v + VARIABLES[NAMES[i]].offset);
        if (!isfinite(values[i]))
            return native_refuse(c, "input %s = %s is not finite", VARIABLES[NAMES[i]].name,
                                 native_repr(values[i], repr, sizeof repr));
    }
    return 0;
}

#if POINT_MASS
#define TORQUE(field) CDPR_POINT_MASS_TORQUE_##field             /* cdpr/point_mass/layout.h's */

/* distributed_torques(state, reference, kp, kd, model, lower, upper, hint) on the kernel */
static int law(Instance *c, const double *values, double *force)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    double inputs[TORQUE(INPUTS_SIZE)(N_CABLES)], outputs[TORQUE(OUTPUTS_SIZE)(N_CABLES)];
    signed char active_set[N_CABLES];
    for (int i = 0; i < STATES; i++)
        inputs[TORQUE(INPUTS_STATE) + i] = values[i];
    for (int i = 0; i < REFERENCES; i++)
        inputs[TORQUE(INPUTS_REFERENCE) + i] = values[STATES + i];
    for (int p = 0; p < 2; p++)
        inputs[TORQUE(INPUTS_KP) + p] = s->kp[p], inputs[TORQUE(INPUTS_KD) + p] = s->kd[p];
    for (int i = 0; i < N_CABLES; i++)
        inputs[TORQUE(INPUTS_LOWER) + i] = v->tau_min, inputs[TORQUE(INPUTS_UPPER)(N_CABLES) + i] = v->tau_max;
    int found = cdpr_point_mass_torques(N_CABLES, s->model, inputs, ACTIVE_SETS, &s->distribution.sets[0][0],
                                        hint_of(&s->distribution), outputs, active_set);
    if (found < 0)
        return point_mass_domain_error(c, v->x, v->y, s->model);
    keep_active_set(&s->distribution, found, active_set);
    force[0] = outputs[TORQUE(OUTPUTS_FORCE)], force[1] = outputs[TORQUE(OUTPUTS_FORCE) + 1];
    for (int i = 0; i < N_CABLES; i++)
        v->tau[i] = outputs[TORQUE(OUTPUTS_TAU) + i];
    v->saturated = found & SATURATED;
    return 0;
}
#else
/* cdpr.rigid_body.control.rigid_body_torques(state, carriages, reference, kp, kd, model, tension_solver) */
static int law(Instance *c, const double *values, double *wrench)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    const RigidBodyModel *model = &s->model;
    const double *pose = values, *rates = values + 3, *reference = values + STATES;
    double acceleration[3], q[N_Q], qd[N_Q], structure[3][N_CABLES], t_min[N_CABLES], t_max[N_CABLES];
    Motion motion;
    int solved, status;
    for (int p = 0; p < 3; p++) {
        acceleration[p] = s->kp[p] * (reference[p] - pose[p]) + s->kd[p] * (reference[3 + p] - rates[p])
                          + reference[6 + p];
        wrench[p] = model->mass[p] * acceleration[p] - model->gravity[p];
        q[p] = pose[p], qd[p] = rates[p];
    }
    for (int k = 0; k < N_CARRIAGES; k++)                /* the carriages as measured, at rest */
        q[3 + k] = values[STATES + REFERENCES + k], qd[3 + k] = 0.0;
    if ((status = cable_motion(c, q, qd, model, &motion)))
        return status;
    for (int i = 0; i < N_CABLES; i++) {
        for (int p = 0; p < 3; p++)
            structure[p][i] = 0.0;
        for (int e = 0; e < motion.count[i]; e++)
            if (motion.coordinates[i][e] < 3)
                structure[motion.coordinates[i][e]][i] = -motion.entries[i][e];
        t_min[i] = model->tension_min, t_max[i] = model->tension_max;
    }
    if ((status = solve_tensions(c, (const double (*)[N_CABLES])structure, wrench, t_min, t_max, v->tension_solver,
                                 (const signed char (*)[N_CABLES])s->qp_sets, v->T_set, &solved)))
        return status;
    if (!solved)          /* the winches deliver the best effort as the end-effector moves under it, not as asked */
        for (int p = 0; p < 3; p++) {
            double sum = 0.0;
            for (int i = 0; i < N_CABLES; i++)
                sum += structure[p][i] * v->T_set[i];
            acceleration[p] = (sum + model->gravity[p]) / model->mass[p];
        }
    double r = model->drum_radius;
    for (int i = 0; i < N_CABLES; i++) {
        double length_acceleration = motion.convective[i];
        for (int e = 0; e < motion.count[i]; e++)
            if (motion.coordinates[i][e] < 3)
                length_acceleration += motion.entries[i][e] * acceleration[motion.coordinates[i][e]];
        v->tau[i] = r * v->T_set[i] - (model->inertia[i] * length_acceleration + model->motor_damping[i]
                                       * motion.rates[i]) / r;
    }
    v->saturated = !solved;
    return 0;
}
#endif

int model_evaluate(Instance *c)
{
    Variables *v = &c->values.v;
    double values[MEASURED], force[AXES] = {0.0}, sum = 0.0;
    char repr[AXES][REPR_CAPACITY];
    if (measured(c, values) || law(c, values, force))
        return REFUSED;
    for (int p = 0; p < AXES; p++)
        sum += force[p];
    if (!isfinite(sum)) {                      /* math.isfinite(sum(force)): an overflowing sum too */
        for (int p = 0; p < AXES; p++)
            native_repr(force[p], repr[p], sizeof repr[p]);
#if POINT_MASS
        return native_refuse(c, "virtual force F_V = (%s, %s) is not finite", repr[0], repr[1]);
#else
        return native_refuse(c, "virtual force F_V = (%s, %s, %s) is not finite", repr[0], repr[1], repr[2]);
#endif
    }
    for (int p = 0; p < AXES; p++)
        v->Fv[p] = force[p];
    return 0;
}

int model_step(Instance *c, double t, double h)
{
    (void)c, (void)t, (void)h;                  /* a static law: the outputs follow the inputs */
    return 0;
}

#endif
