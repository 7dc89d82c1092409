/* Ports of cdpr/rigid_body/geometry.py and model.py (the cable geometry, its Jacobian and Hessians, the
 * rigid-cable dynamics, the pretensioned start), of fmus/rigid_body_robot.robot_model and of
 * cdpr/rigid_body/split.py's split_plant (the plant array laid out as cdpr/rigid_body/layout.h says). */
#include <math.h>

#include "ports.h"

void robot_model(RigidBodyModel *model, const RobotParameters *p, const double (*travel)[2], double tension_min,
                 double tension_max)
{
    model->mass[0] = p->m_e, model->mass[1] = p->m_e, model->mass[2] = p->I_e;
    model->damping[0] = 0.0, model->damping[1] = 0.0, model->damping[2] = 0.0;
    model->gravity[0] = p->m_e * p->g_x, model->gravity[1] = p->m_e * p->g_y, model->gravity[2] = 0.0;
    for (int k = 0; k < N_CARRIAGES; k++) {
        /* the carriages of robot_model carry no mass or damping: their dynamics are CarriageDynamics' */
        model->mass[3 + k] = 0.0, model->damping[3 + k] = 0.0, model->gravity[3 + k] = 0.0 * p->g_x;
        model->travel[k][0] = travel[k][0], model->travel[k][1] = travel[k][1];
    }
    for (int i = 0; i < N_CABLES; i++) {
        int k = ROUTING[i];
        if (k >= 0) {
            model->coordinate[i] = 3 + k;
            model->pulley_x[i] = p->v_x[i];
            model->pulley_y[i] = p->guide_y[k] + p->v_y[i];
            model->winch_x[i] = p->A_x[i];
            /* the loader checked that neither sign changes over the travel: take them at its middle */
            model->run_direction[i] = copysign(1.0, model->pulley_x[i] + 0.5 * ((0.0 + travel[k][0]) + travel[k][1])
                                                        - model->winch_x[i]);
            model->run_side[i] = copysign(1.0, p->A_y[i] - model->pulley_y[i]);
        } else {
            model->coordinate[i] = -1;
            model->pulley_x[i] = model->winch_x[i] = p->A_x[i];
            model->pulley_y[i] = p->A_y[i];
            model->run_direction[i] = model->run_side[i] = 1.0;
        }
        model->distal_x[i] = p->b_x[i], model->distal_y[i] = p->b_y[i];
        model->inertia[i] = p->J ? p->J[i] : NAN;
        model->motor_damping[i] = p->b_m ? p->b_m[i] : NAN;
    }
    model->pulley_radius = N_CARRIAGES > 0 ? p->r_p : 0.0;
    model->drum_radius = p->r_w;
    model->tension_min = tension_min, model->tension_max = tension_max;
    model->axial_stiffness = p->EA, model->axial_damping = p->c_a;
}

/* cable_geometry(q, model): per cable (L, u_x, u_y, rb_x, rb_y, L_2) */
int cable_geometry(Instance *c, const double *q, const RigidBodyModel *model, double (*geometry)[GEOMETRY_FIELDS])
{
    double x = q[0], y = q[1], delta = q[2], radius = model->pulley_radius;
    if (isinf(delta))                          /* math.cos refuses an infinity */
        return native_refuse(c, "math domain error");
    double cosine = cos(delta), sine = sin(delta);
    for (int i = 0; i < N_CABLES; i++) {
        int k = model->coordinate[i];
        double px = model->pulley_x[i], py = model->pulley_y[i], wx = model->winch_x[i];
        double sd = model->run_direction[i], side = model->run_side[i];
        double bx0 = model->distal_x[i], by0 = model->distal_y[i];
        double rbx = cosine * bx0 - sine * by0, rby = sine * bx0 + cosine * by0;
        double cx = k >= 0 ? px + q[k] : px;
        double dx = x + rbx - cx, dy = y + rby - py;
        double d2 = dx * dx + dy * dy, tangent2 = d2 - radius * radius;
        if (!(tangent2 > SPLIT(ON_PULLEY))) {
            native_refuse(c, "distal anchor (%.6g, %.6g) m is on the pulley or anchor at (%.6g, %.6g) m", x + rbx,
                          y + rby, cx, py);
            return PORT_DOMAIN;
        }
        double tangent = sqrt(tangent2);
        double wrap = asin(radius / sqrt(d2)) + atan2(-side * dy, sd * dx);
        if (radius > 0.0 && wrap < 0.0) {
            native_refuse(c, "distal anchor (%.6g, %.6g) m is behind the run of its cable onto the pulley at "
                             "(%.6g, %.6g) m", x + rbx, y + rby, cx, py);
            return PORT_DOMAIN;
        }
        double turn = radius * sd * side;
        geometry[i][0] = sd * (cx - wx) + radius * wrap + tangent;
        geometry[i][1] = (tangent * dx + turn * dy) / d2;
        geometry[i][2] = (tangent * dy - turn * dx) / d2;
        geometry[i][3] = rbx, geometry[i][4] = rby, geometry[i][5] = tangent;
    }
    return 0;
}

int cable_lengths(Instance *c, const double *q, const RigidBodyModel *model, double *lengths)
{
    double geometry[N_CABLES][GEOMETRY_FIELDS];
    int status = cable_geometry(c, q, model, geometry);
    for (int i = 0; !status && i < N_CABLES; i++)
        lengths[i] = geometry[i][0];
    return status;
}

/* _jacobian_entries(g, k, run_direction): the non-zero entries (coordinate, dL_i/dq) of one row, in order */
static int jacobian_entries(const double *g, int k, double run_direction, int *coordinates, double *entries)
{
    double ux = g[1], uy = g[2], rbx = g[3], rby = g[4];
    coordinates[0] = 0, entries[0] = ux;
    coordinates[1] = 1, entries[1] = uy;
    coordinates[2] = 2, entries[2] = rbx * uy - rby * ux;
    if (k < 0)
        return 3;
    coordinates[3] = k, entries[3] = run_direction - ux;
    return 4;
}

int length_jacobian(Instance *c, const double *q, const RigidBodyModel *model, double (*rows)[N_Q])
{
    double geometry[N_CABLES][GEOMETRY_FIELDS], entries[4];
    int coordinates[4], status = cable_geometry(c, q, model, geometry);
    for (int i = 0; !status && i < N_CABLES; i++) {
        int count = jacobian_entries(geometry[i], model->coordinate[i], model->run_direction[i], coordinates, entries);
        for (int p = 0; p < N_Q; p++)
            rows[i][p] = 0.0;
        for (int e = 0; e < count; e++)
            rows[i][coordinates[e]] = entries[e];
    }
    return status;
}

int length_hessians(Instance *c, const double *q, const RigidBodyModel *model, double (*hessians)[N_Q][N_Q])
{
    double geometry[N_CABLES][GEOMETRY_FIELDS];
    int status = cable_geometry(c, q, model, geometry);
    for (int i = 0; !status && i < N_CABLES; i++) {
        double ux = geometry[i][1], uy = geometry[i][2], rbx = geometry[i][3], rby = geometry[i][4];
        double tangent = geometry[i][5], transverse[N_Q];
        transverse[0] = -uy, transverse[1] = ux, transverse[2] = ux * rbx + uy * rby;
        for (int p = 3; p < N_Q; p++)
            transverse[p] = 0.0;
        if (model->coordinate[i] >= 0)
            transverse[model->coordinate[i]] = uy;
        for (int a = 0; a < N_Q; a++)
            for (int b = 0; b < N_Q; b++)
                hessians[i][a][b] = transverse[a] * transverse[b] / tangent;
        hessians[i][2][2] -= ux * rbx + uy * rby;
    }
    return status;
}

int pretensioned_joint_angles(Instance *c, const double *q, const double *tensions, const RigidBodyModel *model,
                              double *alpha)
{
    double lengths[N_CABLES];
    int status = cable_lengths(c, q, model, lengths);
    for (int i = 0; !status && i < N_CABLES; i++)
        alpha[i] = (0.0 - lengths[i] / (1.0 + tensions[i] / model->axial_stiffness)) / model->drum_radius;
    return status;
}

/* solve_spd(matrix, rhs): Cholesky on plain floats */
static int solve_spd(Instance *c, double (*matrix)[N_Q], const double *rhs, double *z)
{
    double lower[N_Q][N_Q] = {{0.0}};
    for (int i = 0; i < N_Q; i++)
        for (int j = 0; j <= i; j++) {
            double s = matrix[i][j];
            for (int p = 0; p < j; p++)
                s -= lower[i][p] * lower[j][p];
            if (i == j) {
                if (!(s > 0.0)) {
                    native_refuse(c, "mass matrix is not positive definite");
                    return PORT_DOMAIN;
                }
                lower[i][i] = sqrt(s);
            } else {
                lower[i][j] = s / lower[j][j];
            }
        }
    for (int i = 0; i < N_Q; i++) {
        double s = rhs[i];
        for (int p = 0; p < i; p++)
            s -= lower[i][p] * z[p];
        z[i] = s / lower[i][i];
    }
    for (int i = N_Q - 1; i >= 0; i--) {
        double s = z[i];
        for (int p = i + 1; p < N_Q; p++)
            s -= lower[p][i] * z[p];
        z[i] = s / lower[i][i];
    }
    return 0;
}

int cable_motion(Instance *c, const double *q, const double *qd, const RigidBodyModel *model, Motion *motion)
{
    double geometry[N_CABLES][GEOMETRY_FIELDS], omega = qd[2];
    int status = cable_geometry(c, q, model, geometry);
    for (int i = 0; !status && i < N_CABLES; i++) {
        const double *g = geometry[i];
        int k = model->coordinate[i], *coordinates = motion->coordinates[i];
        double *entries = motion->entries[i], rate = 0.0;
        int count = motion->count[i] = jacobian_entries(g, k, model->run_direction[i], coordinates, entries);
        for (int e = 0; e < count; e++)
            rate += entries[e] * qd[coordinates[e]];
        /* the transverse speed of B_i - c_i turns u_i; the rotation of b_i adds its centripetal term */
        double ux = g[1], uy = g[2], rbx = g[3], rby = g[4], tangent = g[5];
        double vx = qd[0] - omega * rby - (k >= 0 ? qd[k] : 0.0), vy = qd[1] + omega * rbx;
        double transverse = ux * vy - uy * vx;
        motion->rates[i] = rate;
        motion->convective[i] = transverse * transverse / tangent - (ux * rbx + uy * rby) * omega * omega;
    }
    return status;
}

/* _rigid_acceleration(q, qd, tau, model): q'' of the rigid-cable equation, and cable_motion's */
static int rigid_acceleration(Instance *c, const double *q, const double *qd, const double *tau,
                              const RigidBodyModel *model, double *qdd, Motion *motion)
{
    double matrix[N_Q][N_Q], rhs[N_Q], r = model->drum_radius;
    int status = cable_motion(c, q, qd, model, motion);
    if (status)
        return status;
    for (int p = 0; p < N_Q; p++) {
        rhs[p] = model->gravity[p] - model->damping[p] * qd[p];
        for (int s = 0; s < N_Q; s++)
            matrix[p][s] = 0.0;
        matrix[p][p] = model->mass[p];
    }
    for (int i = 0; i < N_CABLES; i++) {
        const int *coordinates = motion->coordinates[i];
        const double *entries = motion->entries[i];
        double j = model->inertia[i], b = model->motor_damping[i], reflected = j / (r * r);
        for (int e = 0; e < motion->count[i]; e++) {
            double scaled = reflected * entries[e];
            for (int f = 0; f < motion->count[i]; f++)
                matrix[coordinates[e]][coordinates[f]] += scaled * entries[f];
        }
        double force = (tau[i] + (j * motion->convective[i] + b * motion->rates[i]) / r) / r;
        for (int e = 0; e < motion->count[i]; e++)
            rhs[coordinates[e]] -= entries[e] * force;
    }
    return solve_spd(c, matrix, rhs, qdd);
}

/* rigid_derivative(state, tau, model) */
static int rigid_derivative(Instance *c, const double *state, const double *tau, const RigidBodyModel *model,
                            double *rate)
{
    Motion motion;
    for (int p = 0; p < N_Q; p++)
        rate[p] = state[N_Q + p];
    return rigid_acceleration(c, state, state + N_Q, tau, model, rate + N_Q, &motion);
}

/* cdpr.integrators.rk4_step(rigid_derivative, state, h, tau, model) */
int rigid_step(Instance *c, const double *state, const double *tau, double h, const RigidBodyModel *model,
               double *next)
{
    double k[4][2 * N_Q], stage[2 * N_Q], half = 0.5 * h, sixth;
    int status = rigid_derivative(c, state, tau, model, k[0]);
    for (int s = 1; !status && s < 4; s++) {
        double step = s < 3 ? half : h;
        for (int i = 0; i < 2 * N_Q; i++)
            stage[i] = state[i] + step * k[s - 1][i];
        status = rigid_derivative(c, stage, tau, model, k[s]);
    }
    if (status)
        return status;
    sixth = h / 6.0;
    for (int i = 0; i < 2 * N_Q; i++)
        next[i] = state[i] + sixth * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
    return 0;
}

int rigid_tensions(Instance *c, const double *state, const double *tau, const RigidBodyModel *model,
                   double *tensions)
{
    Motion motion;
    double qdd[N_Q], r = model->drum_radius;
    int status = rigid_acceleration(c, state, state + N_Q, tau, model, qdd, &motion);
    for (int i = 0; !status && i < N_CABLES; i++) {
        double length_acc = motion.convective[i];
        for (int e = 0; e < motion.count[i]; e++)
            length_acc += motion.entries[i][e] * qdd[motion.coordinates[i][e]];
        tensions[i] = (tau[i] + (model->inertia[i] * length_acc + model->motor_damping[i] * motion.rates[i]) / r) / r;
    }
    return status;
}

void split_plant(const RigidBodyModel *model, double *plant)
{
    plant[SPLIT(PLANT_N)] = N_CABLES, plant[SPLIT(PLANT_N_C)] = N_CARRIAGES;
    plant[SPLIT(PLANT_MASS)] = model->mass[0], plant[SPLIT(PLANT_INERTIA)] = model->mass[2];
    plant[SPLIT(PLANT_GRAVITY_X)] = model->gravity[0], plant[SPLIT(PLANT_GRAVITY_Y)] = model->gravity[1];
    plant[SPLIT(PLANT_PULLEY_RADIUS)] = model->pulley_radius, plant[SPLIT(PLANT_DRUM_RADIUS)] = model->drum_radius;
    plant[SPLIT(PLANT_AXIAL_STIFFNESS)] = model->axial_stiffness;
    plant[SPLIT(PLANT_AXIAL_DAMPING)] = model->axial_damping;
    for (int i = 0; i < N_CABLES; i++) {
        double *cable = plant + SPLIT(PLANT_CABLES) + SPLIT(CABLE_SIZE) * i;
        int k = model->coordinate[i];
        cable[SPLIT(CABLE_CARRIAGE)] = k >= 0 ? k - 3 : -1;
        cable[SPLIT(CABLE_PULLEY_X)] = model->pulley_x[i], cable[SPLIT(CABLE_PULLEY_Y)] = model->pulley_y[i];
        cable[SPLIT(CABLE_WINCH_X)] = model->winch_x[i];
        cable[SPLIT(CABLE_RUN_DIRECTION)] = model->run_direction[i], cable[SPLIT(CABLE_RUN_SIDE)] = model->run_side[i];
        cable[SPLIT(CABLE_DISTAL_X)] = model->distal_x[i], cable[SPLIT(CABLE_DISTAL_Y)] = model->distal_y[i];
        cable[SPLIT(CABLE_UNSTRETCHED0)] = 0.0;           /* unstretched length at alpha = 0: the encoder zero */
        cable[SPLIT(CABLE_INERTIA)] = model->inertia[i], cable[SPLIT(CABLE_MOTOR_DAMPING)] = model->motor_damping[i];
    }
}
