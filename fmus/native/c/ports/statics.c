/* Ports of cdpr/rigid_body/statics.py: the static equilibrium of a pose with T_1 fixed (Newton's method with
 * backtracking over carriages, the linear solve of fixed anchors, the tensions nearest T_o* on more
 * than four cables), with its messages. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ports.h"

#define MAX_ITERATIONS 50
#define MIN_STEP_FRACTION (1.0 / 1024.0)      /* 2.0 ** -10 */

static const char *pose_text(const double *pose, char *buffer, size_t size)
{
    snprintf(buffer, size, "pose (x, y, delta) = (%.6g m, %.6g m, %.6g rad)", pose[0], pose[1], pose[2]);
    return buffer;
}

/* net_force(q, tensions, model): W - J_L^T T per coordinate */
static int net_force(Instance *c, const double *q, const double *tensions, const RigidBodyModel *model,
                     double *force)
{
    double rows[N_CABLES][N_Q];
    int status = length_jacobian(c, q, model, rows);
    for (int p = 0; !status && p < N_Q; p++) {
        double sum = 0.0;
        for (int i = 0; i < N_CABLES; i++)
            sum += rows[i][p] * tensions[i];
        force[p] = model->gravity[p] - sum;
    }
    return status;
}

/* rest_tensions(q, model, tension_offset): T_o 1 + (J_L^T)^+ (W - J_L^T T_o 1) */
static int rest_tensions(Instance *c, const double *q, const RigidBodyModel *model, double offset, double *tensions)
{
    double rows[N_CABLES][N_Q], offsets[N_CABLES], residual[N_Q], transposed[N_Q * N_CABLES], change[N_CABLES];
    int status = length_jacobian(c, q, model, rows);
    for (int i = 0; i < N_CABLES; i++)
        offsets[i] = offset;
    if (!status)
        status = net_force(c, q, offsets, model, residual);
    for (int p = 0; p < N_Q; p++)
        for (int i = 0; i < N_CABLES; i++)
            transposed[p * N_CABLES + i] = rows[i][p];
    if (!status)
        status = least_norm(c, N_Q, N_CABLES, transposed, residual, change, NULL);
    for (int i = 0; !status && i < N_CABLES; i++)
        tensions[i] = offset + change[i];
    return status;
}

#if N_CABLES == 4
/* _conventional_tensions(pose, model, tension_fixed): T_2, T_3, T_4 of J_L^T T = W */
static int conventional_tensions(Instance *c, const double *pose, const RigidBodyModel *model, double fixed,
                                 double *tensions)
{
    double rows[N_CABLES][N_Q], matrix[9], rhs[3];
    int status = length_jacobian(c, pose, model, rows);
    if (status)
        return status;
    for (int p = 0; p < 3; p++) {
        for (int i = 1; i < 4; i++)
            matrix[p * 3 + i - 1] = rows[i][p];
        rhs[p] = model->gravity[p] - rows[0][p] * fixed;
    }
    return solve(c, 3, matrix, rhs, tensions);
}

/* the unknowns z = (T_2..T_4, x_c...) as q and the tensions */
static void unpack(const double *pose, double fixed, const double *z, double *q, double *tensions)
{
    q[0] = pose[0], q[1] = pose[1], q[2] = pose[2];
    for (int p = 3; p < N_Q; p++)
        q[p] = z[p];
    tensions[0] = fixed, tensions[1] = z[0], tensions[2] = z[1], tensions[3] = z[2];
}

/* residual(z): the net force, or 1 where the geometry has none (a DomainError) */
static int residual(Instance *c, const double *pose, double fixed, const double *z, const RigidBodyModel *model,
                    double *force)
{
    double q[N_Q], tensions[N_CABLES];
    unpack(pose, fixed, z, q, tensions);
    int status = net_force(c, q, tensions, model, force);
    return status == PORT_DOMAIN ? 1 : status;
}

/* _carriage_equilibrium(pose, model, tension_fixed, guess) */
static int carriage_equilibrium(Instance *c, const double *pose, const RigidBodyModel *model, double fixed,
                                const double *guess_q, const double *guess_tensions, double *q, double *tensions)
{
    double z[N_Q], force[N_Q], trial[N_Q], trial_force[N_Q], step[N_Q], minus[N_Q], jacobian[N_Q * N_Q];
    char list[512];
    for (int i = 0; i < 3; i++)
        z[i] = guess_q ? guess_tensions[1 + i] : fixed;
    for (int k = 0; k < N_CARRIAGES; k++) {
        double raised = model->travel[k][0] > pose[0] ? model->travel[k][0] : pose[0];  /* min(max(x, lo), hi) */
        z[3 + k] = guess_q ? guess_q[3 + k] : model->travel[k][1] < raised ? model->travel[k][1] : raised;
    }
    int status = residual(c, pose, fixed, z, model, force);
    if (status == 1) {
        native_refuse(c, "the start %s is outside the geometric domain", python_list_repr(z, N_Q, list, sizeof list));
        return PORT_DOMAIN;
    }
    if (status)
        return status;
    double norm = python_hypot(N_Q, force);
    for (int iteration = 0; iteration < MAX_ITERATIONS; iteration++) {
        double rows[N_CABLES][N_Q], hessians[N_CABLES][N_Q][N_Q], qz[N_Q], tz[N_CABLES];
        unpack(pose, fixed, z, qz, tz);
        if ((status = length_jacobian(c, qz, model, rows)) || (status = length_hessians(c, qz, model, hessians)))
            return status;
        for (int p = 0; p < N_Q; p++) {
            for (int i = 1; i < 4; i++)
                jacobian[p * N_Q + i - 1] = -rows[i][p];
            for (int col = 3; col < N_Q; col++) {
                double sum = 0.0;
                for (int i = 0; i < N_CABLES; i++)
                    sum += tz[i] * hessians[i][p][col];
                jacobian[p * N_Q + col] = -sum;
            }
            minus[p] = -force[p];
        }
        if ((status = solve(c, N_Q, jacobian, minus, step)))
            return status;
        double fraction = 1.0;
        int improved = 0;
        while (fraction >= MIN_STEP_FRACTION) {
            for (int p = 0; p < N_Q; p++)
                trial[p] = z[p] + fraction * step[p];
            status = residual(c, pose, fixed, trial, model, trial_force);
            if (status < 0)
                return status;
            double trial_norm = status ? INFINITY : python_hypot(N_Q, trial_force);
            if (trial_norm < norm) {
                memcpy(z, trial, sizeof z);
                memcpy(force, trial_force, sizeof force);
                norm = trial_norm;
                improved = 1;
                break;
            }
            fraction *= 0.5;
        }
        if (!improved)
            break;
    }
    unpack(pose, fixed, z, q, tensions);
    return 0;
}
#endif

/* _check_limits(pose, q, tensions, model) */
static int check_limits(Instance *c, const double *pose, const double *q, const double *tensions,
                        const RigidBodyModel *model)
{
    char problems[REASON_CAPACITY] = "", text[128];
    double low = model->tension_min, high = model->tension_max, tolerance = 1e-9 * high;
    size_t used = 0;
    for (int i = 0; i < N_CABLES; i++)
        if (!(low - tolerance <= tensions[i] && tensions[i] <= high + tolerance))
            used += (size_t)snprintf(problems + used, sizeof problems - used, "%sT_%d = %.6g N is outside [%.6g, %.6g] N",
                                     used ? "; " : "", i + 1, tensions[i], low, high);
    for (int k = 0; k < N_CARRIAGES && used < sizeof problems; k++)
        if (!(model->travel[k][0] <= q[3 + k] && q[3 + k] <= model->travel[k][1]))
            used += (size_t)snprintf(problems + used, sizeof problems - used,
                                     "%scarriage %d at x = %.6g m is outside its travel [%.6g, %.6g] m", used ? "; " : "",
                                     k + 1, q[3 + k], model->travel[k][0], model->travel[k][1]);
    if (used)
        return native_refuse(c, "%s is not statically feasible: %s", pose_text(pose, text, sizeof text), problems);
    return 0;
}

int static_equilibrium(Instance *c, const double *pose, const RigidBodyModel *model, double tension_fixed,
                       const double *guess_q, const double *guess_tensions, const double *carriages, double *q,
                       double *tensions)
{
    char text[128], reason[REASON_CAPACITY];
    double force[N_Q];
    int status;
    if (N_CABLES > 4 && N_Q > 3 && !carriages)
        return native_refuse(c, "%d cables over %d carriages: the statics leave the carriage positions free besides "
                                "%d tensions; they are solved for 4 cables over carriages (T_1 = T_o*), for more from "
                                "fixed anchors, and with the carriages held where given: a tension distribution that "
                                "also places the carriages is not implemented", N_CABLES, N_CARRIAGES, N_CABLES - 3);
    double scale = python_hypot(N_Q, model->gravity) + model->tension_max;
    q[0] = pose[0], q[1] = pose[1], q[2] = pose[2];
    if (N_CABLES > 4) {
        for (int k = 0; k < N_CARRIAGES; k++)
            q[3 + k] = carriages[k];
        status = rest_tensions(c, q, model, tension_fixed, tensions);
    } else {
#if N_CABLES == 4
        if (N_Q == 3) {
            tensions[0] = tension_fixed;
            status = conventional_tensions(c, pose, model, tension_fixed, tensions + 1);
        } else {
            status = carriage_equilibrium(c, pose, model, tension_fixed, guess_q, guess_tensions, q, tensions);
        }
#else
        (void)guess_q, (void)guess_tensions;
        status = native_refuse(c, "%d cables cannot hold a rigid body at rest", N_CABLES);
#endif
    }
    if (status == PORT_DOMAIN) {
        snprintf(reason, sizeof reason, "%s", c->reason);
        native_refuse(c, "%s: the solver left the model's domain (%s)", pose_text(pose, text, sizeof text), reason);
        return PORT_STATICS;
    }
    if (status == PORT_SINGULAR) {
        native_refuse(c, "%s: the cables are singular there and cannot balance the end-effector",
                      pose_text(pose, text, sizeof text));
        return PORT_STATICS;
    }
    if (status)
        return status;
    if ((status = net_force(c, q, tensions, model, force)))
        return status;
    double residual_norm = python_hypot(N_Q, force);
    if (!(residual_norm <= 1e-9 * scale)) {
        native_refuse(c, "%s: no static equilibrium found (the solver stopped with a force residual of %.3g N)",
                      pose_text(pose, text, sizeof text), residual_norm);
        return PORT_STATICS;
    }
    return check_limits(c, pose, q, tensions, model) ? PORT_STATICS : 0;
}
