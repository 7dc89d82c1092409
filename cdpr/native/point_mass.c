/* Kernels of the point-mass robot, for n cables: the RK4 step, and the cable tensions with the cable
 * lengths and motor encoders (cdpr/point_mass.py, cdpr/integrators.py), the computed-torque force
 * distributed within bounds (cdpr/control.py, cdpr/tension_distribution.py), and paper A's circle with
 * its joint references and the tensions it needs (cdpr/point_mass.py).
 *
 * Each line follows the plain-float code operation for operation, in its order, so that both round
 * alike: the Python code is the reference, this is its typed copy. A model is the array
 * (m, r, A_x[n], A_y[n], J[n], C[n], g_x, g_y) in the units of cdpr.point_mass.PointMassModel. A function
 * returns DOMAIN_ERROR where the plain-float code raises, which the wrapper then reports by running it.
 */
#include <math.h>

#define DOMAIN_ERROR (-1)
#define FREE 0
#define LOWER (-1)
#define UPPER 1

/* structure_matrix(): unit vectors u_i towards the anchors and the cable lengths at (x, y). */
static int structure(int n, const double *model, double x, double y, double *ux, double *uy, double *lengths)
{
    const double *anchors_x = model + 2, *anchors_y = model + 2 + n;
    if (!(isfinite(x) && isfinite(y)))
        return DOMAIN_ERROR;
    for (int i = 0; i < n; i++) {
        double dx = anchors_x[i] - x, dy = anchors_y[i] - y;
        double length = sqrt(dx * dx + dy * dy);
        if (!(length > 1e-9))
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
    double m = model[0], r = model[1], vx = state[2], vy = state[3];
    const double *inertia = model + 2 + 2 * n, *damping = model + 2 + 3 * n, *gravity = model + 2 + 4 * n;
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

/* step_state(): the state after one RK4 step, rk4_step() on derivative(), of ``inputs`` =
 * (state 4, tau n, h). */
int cdpr_point_mass_step(int n, const double *model, const double *inputs, double *next)
{
    const double *state = inputs, *tau = inputs + 4;
    double h = inputs[4 + n], k1[4], k2[4], k3[4], k4[4], half = 0.5 * h, sixth = h / 6.0;
    if (derivative(n, model, state, tau, k1) || stage_derivative(n, model, state, half, k1, tau, k2)
        || stage_derivative(n, model, state, half, k2, tau, k3) || stage_derivative(n, model, state, h, k3, tau, k4))
        return DOMAIN_ERROR;
    for (int i = 0; i < 4; i++)
        next[i] = state[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}

/* cable_tensions() and cable_kinematics(): what the plant's cables read at ``inputs`` = (state 4, tau n),
 * ``outputs`` = (T n, L n, alpha n, alpha_dot n): the tensions T = (tau - J alpha'' - C alpha') / r (N) of
 * the rigid-cable model, the cable lengths and the motor encoders. */
int cdpr_point_mass_cables(int n, const double *model, const double *inputs, double *outputs)
{
    const double *state = inputs, *tau = inputs + 4;
    double r = model[1], vx = state[2], vy = state[3], acc[2], ux[n], uy[n], *lengths = outputs + n;
    const double *inertia = model + 2 + 2 * n, *damping = model + 2 + 3 * n;
    if (acceleration(n, model, state, tau, acc, ux, uy, lengths))
        return DOMAIN_ERROR;
    for (int i = 0; i < n; i++) {
        double along = ux[i] * vx + uy[i] * vy;
        double turning = -(vx * vx + vy * vy - along * along) / lengths[i];
        double alpha_rate = along / r;
        double alpha_acc = (ux[i] * acc[0] + uy[i] * acc[1] + turning) / r;
        outputs[i] = (tau[i] - inertia[i] * alpha_acc - damping[i] * alpha_rate) / r;
        outputs[2 * n + i] = -lengths[i] / r;
        outputs[3 * n + i] = alpha_rate;
    }
    return 0;
}

/* The structure matrix columns and bounds of one tension distribution (tension_distribution()). */
typedef struct {
    int n;
    const double *ux, *uy, *lo, *hi;
    double w1, w2;
} Distribution;

static double clipped(double value, double lo, double hi)
{
    double raised = lo > value ? lo : value;      /* min(max(value, lo), hi), as Python picks */
    return hi < raised ? hi : raised;
}

/* _kkt_solution(): 1 with the forces when the pattern's minimum-norm solution is optimal, else 0. */
static int kkt_solution(const Distribution *d, const signed char *pattern, double tol, double *forces)
{
    double r1 = d->w1, r2 = d->w2, s11 = 0.0, s12 = 0.0, s22 = 0.0;
    for (int i = 0; i < d->n; i++) {
        if (pattern[i] == FREE) {
            s11 += d->ux[i] * d->ux[i];
            s12 += d->ux[i] * d->uy[i];
            s22 += d->uy[i] * d->uy[i];
        } else {
            double b = pattern[i] == LOWER ? d->lo[i] : d->hi[i];
            r1 -= d->ux[i] * b;
            r2 -= d->uy[i] * b;
        }
    }
    double det = s11 * s22 - s12 * s12;
    if (det <= 1e-12 * ((s11 + s22) * (s11 + s22)))
        return 0;
    double nu1 = (s22 * r1 - s12 * r2) / det, nu2 = (s11 * r2 - s12 * r1) / det;
    for (int i = 0; i < d->n; i++) {
        double projected = d->ux[i] * nu1 + d->uy[i] * nu2;
        if (pattern[i] == FREE) {
            if (projected < d->lo[i] - tol || projected > d->hi[i] + tol)
                return 0;
            forces[i] = clipped(projected, d->lo[i], d->hi[i]);
        } else if (pattern[i] == LOWER) {
            if (projected > d->lo[i] + tol)
                return 0;
            forces[i] = d->lo[i];
        } else {
            if (projected < d->hi[i] - tol)
                return 0;
            forces[i] = d->hi[i];
        }
    }
    return 1;
}

/* _edge_solution(): the forces on the zonotope edge ``pattern`` nearest to w, and the residual. */
static void edge_solution(const Distribution *d, const signed char *pattern, double *forces, double *residual)
{
    double r1 = d->w1, r2 = d->w2;
    for (int i = 0; i < d->n; i++)
        if (pattern[i] != FREE) {
            double b = pattern[i] == LOWER ? d->lo[i] : d->hi[i];
            r1 -= d->ux[i] * b;
            r2 -= d->uy[i] * b;
        }
    for (int i = 0; i < d->n; i++) {
        if (pattern[i] == FREE) {
            double free = clipped((d->ux[i] * r1 + d->uy[i] * r2) / (d->ux[i] * d->ux[i] + d->uy[i] * d->uy[i]),
                                  d->lo[i], d->hi[i]);
            r1 -= d->ux[i] * free;
            r2 -= d->uy[i] * free;
            forces[i] = free;
        } else {
            forces[i] = pattern[i] == LOWER ? d->lo[i] : d->hi[i];
        }
    }
    residual[0] = r1, residual[1] = r2;
}

/* _least_squares_optimal(): the KKT conditions of min ||w - S f|| on the box, residual non-zero. */
static int least_squares_optimal(const Distribution *d, const double *forces, const double *residual, double tol)
{
    double r1 = residual[0], r2 = residual[1];
    if (r1 * r1 + r2 * r2 <= tol * tol)
        return 0;
    for (int i = 0; i < d->n; i++) {
        double pull = d->ux[i] * r1 + d->uy[i] * r2;
        if ((forces[i] < d->hi[i] && pull > tol) || (forces[i] > d->lo[i] && pull < -tol))
            return 0;
    }
    return 1;
}

/* _edge_pattern(): cable j free, the others at the bound pushing furthest along the normal. */
static void edge_pattern(const Distribution *d, double n1, double n2, int j, signed char *pattern)
{
    for (int i = 0; i < d->n; i++)
        pattern[i] = i == j ? FREE : (n1 * d->ux[i] + n2 * d->uy[i] > 0.0 ? UPPER : LOWER);
}

/* _nearest_producible() over the edges of _violated_edges() (every edge when ``every``): the edge
 * holding the nearest producible force; 0 when w violates no edge and ``every`` is not set. */
static int nearest_producible(const Distribution *d, double tol, int every, double *forces, signed char *pattern)
{
    int n = d->n, found = 0;
    double best = 0.0, candidate[n], residual[2];
    signed char edge[n];
    for (int j = 0; j < n; j++)
        for (int side = 0; side < 2; side++) {
            double n1 = side ? d->uy[j] : -d->uy[j], n2 = side ? -d->ux[j] : d->ux[j];
            if (!every) {
                double support = 0.0;
                for (int i = 0; i < n; i++) {
                    double along = n1 * d->ux[i] + n2 * d->uy[i];
                    support += along > 0.0 ? along * d->hi[i] : along * d->lo[i];
                }
                if (!(n1 * d->w1 + n2 * d->w2 > support + tol))
                    continue;
            }
            edge_pattern(d, n1, n2, j, edge);
            edge_solution(d, edge, candidate, residual);
            double squared = residual[0] * residual[0] + residual[1] * residual[1];
            if (!found || squared < best) {
                found = 1, best = squared;
                for (int i = 0; i < n; i++)
                    forces[i] = candidate[i], pattern[i] = edge[i];
            }
        }
    return found;
}

/* tension_distribution(): the bounded minimum-norm forces with S f = w. ``sets`` are the n_sets
 * active sets of cdpr.tension_distribution.active_sets(n), row after row; ``hint`` the previous
 * active set or NULL. Returns 0 (1 when saturated) with the active set in ``pattern``, or 2 (3 when
 * saturated) when that is the hint. */
static int distribute(const Distribution *d, int n_sets, const signed char *sets, const signed char *hint,
                      double *forces, signed char *pattern)
{
    int n = d->n, hint_free = 0;
    double most_hi = fabs(d->hi[0]), most_lo = fabs(d->lo[0]);
    for (int i = 1; i < n; i++) {
        if (fabs(d->hi[i]) > most_hi)
            most_hi = fabs(d->hi[i]);
        if (fabs(d->lo[i]) > most_lo)
            most_lo = fabs(d->lo[i]);
    }
    double tol = 1e-12 * (1.0 + most_hi + most_lo);
    if (hint) {
        for (int i = 0; i < n; i++)
            hint_free += hint[i] == FREE;
        if (hint_free > 1) {
            if (kkt_solution(d, hint, tol, forces))
                return 2;
        } else {
            double residual[2];
            edge_solution(d, hint, forces, residual);
            if (least_squares_optimal(d, forces, residual, tol * (1.0 + fabs(d->w1) + fabs(d->w2))))
                return 3;
        }
    }
    if (nearest_producible(d, tol, 0, forces, pattern))
        return 1;
    for (int k = 0; k < n_sets; k++)
        if (kkt_solution(d, sets + k * n, tol, forces)) {
            for (int i = 0; i < n; i++)
                pattern[i] = sets[k * n + i];
            return 0;
        }
    nearest_producible(d, tol, 1, forces, pattern);     /* degenerate geometry: search every edge */
    return 1;
}

/* distributed_torques(): the computed-torque force F_V = M_eq [Kp e + Kd e' + X_r''] + N at ``inputs``
 * = (state 4, reference 6, Kp 2, Kd 2, lower n, upper n), distributed over the torques within
 * [lower, upper]; ``outputs`` = (F_V 2, tau n). Returns as distribute(), or DOMAIN_ERROR for a state
 * out of the domain. */
int cdpr_point_mass_torques(int n, const double *model, const double *inputs, int n_sets, const signed char *sets,
                            const signed char *hint, double *outputs, signed char *active_set)
{
    const double *state = inputs, *reference = inputs + 4, *kp = inputs + 10, *kd = inputs + 12;
    double matrix[3], drift[2], ux[n], uy[n], lengths[n], *force = outputs;
    if (mass_matrix_and_drift(n, model, state, matrix, drift, ux, uy, lengths))
        return DOMAIN_ERROR;
    double a1 = kp[0] * (reference[0] - state[0]) + kd[0] * (reference[2] - state[2]) + reference[4];
    double a2 = kp[1] * (reference[1] - state[1]) + kd[1] * (reference[3] - state[3]) + reference[5];
    force[0] = matrix[0] * a1 + matrix[1] * a2 + drift[0];
    force[1] = matrix[1] * a1 + matrix[2] * a2 + drift[1];
    Distribution d = {n, ux, uy, inputs + 14, inputs + 14 + n, force[0], force[1]};
    return distribute(&d, n_sets, sets, hint, outputs + 2, active_set);
}

/* joint_references(): the motor angles, rates and accelerations of rigid cables along the ``reference``
 * motion (x, y, vx, vy, ax, ay), and the tensions S T = m (X'' - g) distributed within [lower, upper];
 * ``outputs`` = (alpha n, alpha_dot n, alpha_ddot n, T n). Returns as distribute(), or DOMAIN_ERROR for
 * a reference position out of the domain. */
static int references(int n, const double *model, const double *reference, const double *lower,
                      const double *upper, int n_sets, const signed char *sets, const signed char *hint,
                      double *outputs, signed char *active_set)
{
    const double *gravity = model + 2 + 4 * n;
    double m = model[0], r = model[1], vx = reference[2], vy = reference[3], ax = reference[4], ay = reference[5];
    double ux[n], uy[n], lengths[n];
    if (structure(n, model, reference[0], reference[1], ux, uy, lengths))
        return DOMAIN_ERROR;
    double speed2 = vx * vx + vy * vy;
    for (int i = 0; i < n; i++) {
        double along = ux[i] * vx + uy[i] * vy;
        outputs[i] = -lengths[i] / r;
        outputs[n + i] = along / r;
        outputs[2 * n + i] = (ux[i] * ax + uy[i] * ay - (speed2 - along * along) / lengths[i]) / r;
    }
    Distribution d = {n, ux, uy, lower, upper, m * (ax - gravity[0]), m * (ay - gravity[1])};
    return distribute(&d, n_sets, sets, hint, outputs + 3 * n, active_set);
}

/* joint_references(): references() at ``inputs`` = (x, y, vx, vy, ax, ay, lower n, upper n). */
int cdpr_point_mass_joint_references(int n, const double *model, const double *inputs, int n_sets,
                                     const signed char *sets, const signed char *hint, double *outputs,
                                     signed char *active_set)
{
    return references(n, model, inputs, inputs + 6, inputs + 6 + n, n_sets, sets, hint, outputs, active_set);
}

/* circle_reference() of cdpr/trajectory.py: paper A's circle ``circle`` = (R, a'', c_x, c_y, a_0) at time t,
 * ``outputs`` = (x, y, vx, vy, ax, ay). */
void cdpr_circle_reference(double t, const double *circle, double *outputs)
{
    double radius = circle[0], acceleration = circle[1];
    double angle = circle[4] + 0.5 * acceleration * t * t, rate = acceleration * t;
    double s = sin(angle), c = cos(angle);
    outputs[0] = circle[2] + radius * s;
    outputs[1] = circle[3] + radius * c;
    outputs[2] = radius * c * rate;
    outputs[3] = -radius * s * rate;
    outputs[4] = radius * (c * acceleration - s * rate * rate);
    outputs[5] = -radius * (s * acceleration + c * rate * rate);
}

/* circle_references(): the circle at time t and its joint_references(), at ``inputs`` = (t, R, a'', c_x,
 * c_y, a_0, lower n, upper n); ``outputs`` = (x, y, vx, vy, ax, ay, alpha n, alpha_dot n, alpha_ddot n, T n).
 * Returns as references(). */
int cdpr_point_mass_circle_references(int n, const double *model, const double *inputs, int n_sets,
                                      const signed char *sets, const signed char *hint, double *outputs,
                                      signed char *active_set)
{
    cdpr_circle_reference(inputs[0], inputs + 1, outputs);
    return references(n, model, outputs, inputs + 6, inputs + 6 + n, n_sets, sets, hint, outputs + 6, active_set);
}
