/* Kernels of the point-mass robot, for n cables: the RK4 step, and the cable tensions with the cable
 * lengths and motor encoders (cdpr/point_mass/model.py, cdpr/integrators.py), the computed-torque force
 * distributed within bounds (cdpr/point_mass/control.py, by cdpr/tension_distribution/minimum_norm.c), and
 * paper A's circle (cdpr/trajectory.py), a reference motion's joint references and the tensions it needs
 * (cdpr/point_mass/references.py).
 *
 * Each line follows the plain-float code operation for operation, in its order, so that both round
 * alike: the Python code is the reference, this is its typed copy. Every array is laid out as layout.h
 * says (written from cdpr/point_mass/layout.py, which the binding packs by). A function returns
 * DOMAIN_ERROR where the plain-float code raises, which the binding then reports by running it. */
#include <math.h>

#include "kernels.h"
#include "../tension_distribution/minimum_norm.h"

#define DOMAIN_ERROR CDPR_POINT_MASS_DOMAIN_ERROR
#define MODEL(field) (model + CDPR_POINT_MASS_MODEL_##field)

/* structure_matrix(): unit vectors u_i towards the anchors and the cable lengths at (x, y). */
static int structure(int n, const double *model, double x, double y, double *ux, double *uy, double *lengths)
{
    const double *anchors_x = MODEL(ANCHORS_X), *anchors_y = MODEL(ANCHORS_Y(n));
    if (!(isfinite(x) && isfinite(y)))
        return DOMAIN_ERROR;
    for (int i = 0; i < n; i++) {
        double dx = anchors_x[i] - x, dy = anchors_y[i] - y;
        double length = sqrt(dx * dx + dy * dy);
        if (!(length > CDPR_POINT_MASS_ON_ANCHOR))
            return DOMAIN_ERROR;
        ux[i] = dx / length;
        uy[i] = dy / length;
        lengths[i] = length;
    }
    return 0;
}

/* mass_matrix_and_drift(): M_eq = (m11, m12, m22) and N = (n1, n2), the weight -r m g in it, at the
 * state (x, y, vx, vy). */
static int mass_matrix_and_drift(int n, const double *model, const double *state, double *matrix, double *drift,
                                 double *ux, double *uy, double *lengths)
{
    double m = *MODEL(MASS), r = *MODEL(DRUM_RADIUS), vx = state[2], vy = state[3];
    const double *inertia = MODEL(INERTIA(n)), *damping = MODEL(DAMPING(n)), *gravity = MODEL(GRAVITY(n));
    if (structure(n, model, state[0], state[1], ux, uy, lengths))
        return DOMAIN_ERROR;
    double m11 = r * m, m22 = r * m, m12 = 0.0, n1 = 0.0, n2 = 0.0;
    for (int i = 0; i < n; i++) {
        double jr = inertia[i] / r;
        m11 += jr * ux[i] * ux[i];
        m12 += jr * ux[i] * uy[i];
        m22 += jr * uy[i] * uy[i];
        double along = ux[i] * vx + uy[i] * vy;
        double turning = -(vx * vx + vy * vy - along * along) / lengths[i];
        double coefficient = (inertia[i] * turning + damping[i] * along) / r;
        n1 += ux[i] * coefficient;
        n2 += uy[i] * coefficient;
    }
    matrix[0] = m11, matrix[1] = m12, matrix[2] = m22;
    drift[0] = n1 - r * m * gravity[0], drift[1] = n2 - r * m * gravity[1];
    return 0;
}

/* acceleration(): X'' = M_eq^-1 (S tau - N), by solve2() and virtual_force(). */
static int acceleration(int n, const double *model, const double *state, const double *tau, double *acc,
                        double *ux, double *uy, double *lengths)
{
    double matrix[3], drift[2], f1 = 0.0, f2 = 0.0;
    if (mass_matrix_and_drift(n, model, state, matrix, drift, ux, uy, lengths))
        return DOMAIN_ERROR;
    for (int i = 0; i < n; i++) {
        f1 += ux[i] * tau[i];
        f2 += uy[i] * tau[i];
    }
    double b1 = f1 - drift[0], b2 = f2 - drift[1];
    double det = matrix[0] * matrix[2] - matrix[1] * matrix[1];
    acc[0] = (matrix[2] * b1 - matrix[1] * b2) / det;
    acc[1] = (matrix[0] * b2 - matrix[1] * b1) / det;
    return 0;
}

/* derivative(): (vx, vy, ax, ay) of the state under the torques tau. */
static int derivative(int n, const double *model, const double *state, const double *tau, double *rate)
{
    double ux[n], uy[n], lengths[n];
    rate[0] = state[2], rate[1] = state[3];
    return acceleration(n, model, state, tau, rate + 2, ux, uy, lengths);
}

/* The derivative at the RK4 stage state + scale * rate. */
static int stage_derivative(int n, const double *model, const double *state, double scale, const double *rate,
                            const double *tau, double *stage_rate)
{
    double stage[4];
    for (int i = 0; i < 4; i++)
        stage[i] = state[i] + scale * rate[i];
    return derivative(n, model, stage, tau, stage_rate);
}

int cdpr_point_mass_step(int n, const double *model, const double *inputs, double *next)
{
    const double *state = inputs + CDPR_POINT_MASS_STEP_INPUTS_STATE, *tau = inputs + CDPR_POINT_MASS_STEP_INPUTS_TAU;
    double h = inputs[CDPR_POINT_MASS_STEP_INPUTS_H(n)], k1[4], k2[4], k3[4], k4[4];
    double half = 0.5 * h, sixth = h / 6.0;
    if (derivative(n, model, state, tau, k1) || stage_derivative(n, model, state, half, k1, tau, k2)
        || stage_derivative(n, model, state, half, k2, tau, k3) || stage_derivative(n, model, state, h, k3, tau, k4))
        return DOMAIN_ERROR;
    for (int i = 0; i < 4; i++)
        next[i] = state[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

/* cable_tensions() and cable_kinematics(): the tensions T = (tau - J alpha'' - C alpha') / r (N) of the
 * rigid-cable model, the cable lengths and the motor encoders. */
int cdpr_point_mass_cables(int n, const double *model, const double *inputs, double *outputs)
{
    const double *state = inputs + CDPR_POINT_MASS_CABLE_INPUTS_STATE;
    const double *tau = inputs + CDPR_POINT_MASS_CABLE_INPUTS_TAU;
    double r = *MODEL(DRUM_RADIUS), vx = state[2], vy = state[3], acc[2], ux[n], uy[n];
    double *tensions = outputs + CDPR_POINT_MASS_CABLE_OUTPUTS_TENSIONS;
    double *lengths = outputs + CDPR_POINT_MASS_CABLE_OUTPUTS_LENGTHS(n);
    double *alpha = outputs + CDPR_POINT_MASS_CABLE_OUTPUTS_ALPHA(n);
    double *alpha_dot = outputs + CDPR_POINT_MASS_CABLE_OUTPUTS_ALPHA_DOT(n);
    const double *inertia = MODEL(INERTIA(n)), *damping = MODEL(DAMPING(n));
    if (acceleration(n, model, state, tau, acc, ux, uy, lengths))
        return DOMAIN_ERROR;
    for (int i = 0; i < n; i++) {
        double along = ux[i] * vx + uy[i] * vy;
        double turning = -(vx * vx + vy * vy - along * along) / lengths[i];
        double alpha_rate = along / r;
        double alpha_acc = (ux[i] * acc[0] + uy[i] * acc[1] + turning) / r;
        tensions[i] = (tau[i] - inertia[i] * alpha_acc - damping[i] * alpha_rate) / r;
        alpha[i] = -lengths[i] / r;
        alpha_dot[i] = alpha_rate;
    }
    return 0;
}

int cdpr_point_mass_torques(int n, const double *model, const double *inputs, int n_sets, const signed char *sets,
                            const signed char *hint, double *outputs, signed char *active_set)
{
    const double *state = inputs + CDPR_POINT_MASS_TORQUE_INPUTS_STATE;
    const double *reference = inputs + CDPR_POINT_MASS_TORQUE_INPUTS_REFERENCE;
    const double *kp = inputs + CDPR_POINT_MASS_TORQUE_INPUTS_KP, *kd = inputs + CDPR_POINT_MASS_TORQUE_INPUTS_KD;
    double matrix[3], drift[2], columns[2 * n], lengths[n], *force = outputs + CDPR_POINT_MASS_TORQUE_OUTPUTS_FORCE;
    double *ux = columns, *uy = columns + n;     /* the structure matrix, row after row */
    if (mass_matrix_and_drift(n, model, state, matrix, drift, ux, uy, lengths))
        return DOMAIN_ERROR;
    double a1 = kp[0] * (reference[0] - state[0]) + kd[0] * (reference[2] - state[2]) + reference[4];
    double a2 = kp[1] * (reference[1] - state[1]) + kd[1] * (reference[3] - state[3]) + reference[5];
    force[0] = matrix[0] * a1 + matrix[1] * a2 + drift[0];
    force[1] = matrix[1] * a1 + matrix[2] * a2 + drift[1];
    return cdpr_tension_distribution(2, n, columns, force, inputs + CDPR_POINT_MASS_TORQUE_INPUTS_LOWER,
                                     inputs + CDPR_POINT_MASS_TORQUE_INPUTS_UPPER(n), n_sets, sets, hint,
                                     outputs + CDPR_POINT_MASS_TORQUE_OUTPUTS_TAU, active_set);
}

/* joint_references(): the motor angles, rates and accelerations of rigid cables along the `reference`
 * motion (x, y, vx, vy, ax, ay), and the tensions S T = m (X'' - g) distributed within [lower, upper],
 * into the CIRCLE_OUTPUTS after the reference. Returns as cdpr_tension_distribution(), or DOMAIN_ERROR
 * for a reference position out of the domain. */
static int references(int n, const double *model, const double *reference, const double *lower,
                      const double *upper, int n_sets, const signed char *sets, const signed char *hint,
                      double *outputs, signed char *active_set)
{
    const double *gravity = MODEL(GRAVITY(n));
    double m = *MODEL(MASS), r = *MODEL(DRUM_RADIUS), vx = reference[2], vy = reference[3], ax = reference[4];
    double ay = reference[5], columns[2 * n], lengths[n], wrench[2];
    double *ux = columns, *uy = columns + n;     /* the structure matrix, row after row */
    double *alpha = outputs + CDPR_POINT_MASS_CIRCLE_OUTPUTS_ALPHA;
    double *alpha_dot = outputs + CDPR_POINT_MASS_CIRCLE_OUTPUTS_ALPHA_DOT(n);
    double *alpha_ddot = outputs + CDPR_POINT_MASS_CIRCLE_OUTPUTS_ALPHA_DDOT(n);
    if (structure(n, model, reference[0], reference[1], ux, uy, lengths))
        return DOMAIN_ERROR;
    double speed2 = vx * vx + vy * vy;
    for (int i = 0; i < n; i++) {
        double along = ux[i] * vx + uy[i] * vy;
        alpha[i] = -lengths[i] / r;
        alpha_dot[i] = along / r;
        alpha_ddot[i] = (ux[i] * ax + uy[i] * ay - (speed2 - along * along) / lengths[i]) / r;
    }
    wrench[0] = m * (ax - gravity[0]), wrench[1] = m * (ay - gravity[1]);
    return cdpr_tension_distribution(2, n, columns, wrench, lower, upper, n_sets, sets, hint,
                                     outputs + CDPR_POINT_MASS_CIRCLE_OUTPUTS_TENSIONS(n), active_set);
}

void cdpr_point_mass_circle(double t, const double *circle, double *reference)
{
    double radius = circle[0], acceleration = circle[1];
    double angle = circle[4] + 0.5 * acceleration * t * t, rate = acceleration * t;
    double s = sin(angle), c = cos(angle);
    reference[0] = circle[2] + radius * s;
    reference[1] = circle[3] + radius * c;
    reference[2] = radius * c * rate;
    reference[3] = -radius * s * rate;
    reference[4] = radius * (c * acceleration - s * rate * rate);
    reference[5] = -radius * (s * acceleration + c * rate * rate);
}

int cdpr_point_mass_circle_references(int n, const double *model, const double *inputs, int n_sets,
                                      const signed char *sets, const signed char *hint, double *outputs,
                                      signed char *active_set)
{
    double *reference = outputs + CDPR_POINT_MASS_CIRCLE_OUTPUTS_REFERENCE;
    cdpr_point_mass_circle(inputs[CDPR_POINT_MASS_CIRCLE_INPUTS_T], inputs + CDPR_POINT_MASS_CIRCLE_INPUTS_CIRCLE,
                           reference);
    return references(n, model, reference, inputs + CDPR_POINT_MASS_CIRCLE_INPUTS_LOWER,
                      inputs + CDPR_POINT_MASS_CIRCLE_INPUTS_UPPER(n), n_sets, sets, hint, outputs, active_set);
}

int cdpr_point_mass_joint_references(int n, const double *model, const double *inputs, int n_sets,
                                     const signed char *sets, const signed char *hint, double *outputs,
                                     signed char *active_set)
{
    double *reference = outputs + CDPR_POINT_MASS_CIRCLE_OUTPUTS_REFERENCE;
    for (int i = 0; i < 6; i++)
        reference[i] = inputs[CDPR_POINT_MASS_JOINT_INPUTS_REFERENCE + i];
    return references(n, model, reference, inputs + CDPR_POINT_MASS_JOINT_INPUTS_LOWER,
                      inputs + CDPR_POINT_MASS_JOINT_INPUTS_UPPER(n), n_sets, sets, hint, outputs, active_set);
}
