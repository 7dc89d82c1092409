/* Paper B's split plant (cdpr/carriage_split.py) on typed doubles: the cables' accelerations
 * (_evaluate), cable_state, force_rates and plant_step (RK4).
 *
 * Every expression keeps the operand order of the plain-float Python, so that with IEEE doubles
 * (no contraction, no fast-math) and the same libm the results agree with it to the last bits.
 *
 * A plant is one flat array, packed by cdpr/native/carriage.py:
 *   [n_cables, n_carriages, mass, inertia, gravity_x, gravity_y, pulley_radius, drum_radius,
 *    axial_stiffness, axial_damping, then per cable the 11 fields of SplitPlant.cables]
 * A cable state ("detail") is [ax, ay, angular, forces[n_carriages], then per cable the 13 values
 * of carriage_split._evaluate's details]. Each kernel takes its inputs in one array (one copy from
 * Python), laid out as its comment says; a state is (pose, rates, alpha, alpha'), carriages are
 * (x_c..., v_c..., a_c...).
 * Kernels return 0, or 1 where the plain-float code raises (a cable on its pulley, behind its run,
 * wound in whole; an infinite angle): the wrapper then runs that code for its exception. */
#include <math.h>
#include <stddef.h>

#define HEADER 10
#define CABLE 11
#define DETAIL 13

/* accelerations of the end-effector (acc[0..2]) and motors (acc[3..3+n]) at `state` (pose, rates,
 * alpha, alpha'), s seconds into a step; details (13 per cable) when not NULL */
static int evaluate(const double *plant, const double *state, const double *tau, double s,
                    const double *carriages, double *acc, double *details)
{
    int n = (int)plant[0], n_c = (int)plant[1];
    double mass = plant[2], inertia = plant[3];
    double radius = plant[6], r = plant[7], stiffness = plant[8], damping = plant[9];
    double radius2 = radius * radius;
    double x = state[0], y = state[1], delta = state[2], vx = state[3], vy = state[4], omega = state[5];
    double half = 0.5 * s;
    double fx = plant[4], fy = plant[5], moment = 0.0;
    double c, si;
    int i;
    if (isinf(delta))            /* Python's math.cos refuses an infinity */
        return 1;
    c = cos(delta);
    si = sin(delta);
    for (i = 0; i < n; i++) {
        const double *cable = plant + HEADER + CABLE * i;
        int k = (int)cable[0];
        double px = cable[1], py = cable[2], wx = cable[3], sd = cable[4], side = cable[5];
        double bx = cable[6], by = cable[7], l0 = cable[8], j = cable[9], b = cable[10];
        double alpha = state[6 + i], alpha_rate = state[6 + n + i];
        double position = 0.0, vc = 0.0;
        double rbx, rby, cx, dx, dy, d2, tangent2, tangent, length, ux, uy, ddx, ddy;
        double unstretched, stretch, stretch_rate, tension, arm;
        if (k >= 0) {
            double xc = carriages[k], v = carriages[n_c + k], a = carriages[2 * n_c + k];
            position = xc + s * (v + half * a);
            vc = v + s * a;
        }
        rbx = c * bx - si * by;
        rby = si * bx + c * by;
        cx = px + position;
        dx = x + rbx - cx;
        dy = y + rby - py;
        d2 = dx * dx + dy * dy;
        tangent2 = d2 - radius2;
        if (!(tangent2 > 1e-18))
            return 1;
        tangent = sqrt(tangent2);
        length = sd * (cx - wx) + tangent;
        if (radius > 0.0) {
            double sdx = sd * dx, ndy = side * dy, wrap, turn;
            wrap = atan2(radius * sdx - tangent * ndy, tangent * sdx + radius * ndy);
            if (wrap < 0.0)
                return 1;
            length += radius * wrap;
            turn = radius * sd * side;
            ux = (tangent * dx + turn * dy) / d2;
            uy = (tangent * dy - turn * dx) / d2;
        } else {
            ux = dx / tangent;
            uy = dy / tangent;
        }
        ddx = vx - omega * rby - vc;
        ddy = vy + omega * rbx;
        unstretched = l0 - r * alpha;
        if (!(unstretched > 0.0))
            return 1;
        stretch = length - unstretched;
        stretch_rate = ux * ddx + uy * ddy + sd * vc + r * alpha_rate;
        tension = stretch > 0.0 ? stiffness / unstretched * stretch + damping * stretch_rate : 0.0;
        if (tension < 0.0)
            tension = 0.0;
        arm = rbx * uy - rby * ux;
        fx -= ux * tension;
        fy -= uy * tension;
        moment -= arm * tension;
        acc[3 + i] = (tau[i] - b * alpha_rate - r * tension) / j;
        if (details != NULL) {
            double *d = details + DETAIL * i;
            d[0] = tension; d[1] = ux; d[2] = uy; d[3] = arm; d[4] = k; d[5] = sd;
            d[6] = ux * ddy - uy * ddx; d[7] = tangent; d[8] = ux * rbx + uy * rby;
            d[9] = stretch; d[10] = unstretched; d[11] = stretch_rate; d[12] = length;
        }
    }
    acc[0] = fx / mass;
    acc[1] = fy / mass;
    acc[2] = moment / inertia;
    return 0;
}

/* derivative of the state with s appended, as carriage_split.plant_derivative */
static int derivative(const double *plant, const double *state, const double *tau,
                      const double *carriages, double *rate, double *acc)
{
    int n = (int)plant[0], i;
    if (evaluate(plant, state, tau, state[6 + 2 * n], carriages, acc, NULL))
        return 1;
    rate[0] = state[3]; rate[1] = state[4]; rate[2] = state[5];
    rate[3] = acc[0]; rate[4] = acc[1]; rate[5] = acc[2];
    for (i = 0; i < n; i++) {
        rate[6 + i] = state[6 + n + i];
        rate[6 + n + i] = acc[3 + i];
    }
    rate[6 + 2 * n] = 1.0;
    return 0;
}

/* inputs: lag, state, carriages */
int cdpr_cable_state(const double *plant, const double *inputs, double *detail)
{
    int n = (int)plant[0], n_c = (int)plant[1], i;
    double lag = inputs[0];
    const double *state = inputs + 1, *carriages = state + 6 + 2 * n;
    double acc[3 + n], tau[n];
    double *details = detail + 3 + n_c;
    for (i = 0; i < n; i++)
        tau[i] = 0.0;
    if (evaluate(plant, state, tau, lag, carriages, acc, details))
        return 1;
    detail[0] = acc[0]; detail[1] = acc[1]; detail[2] = acc[2];
    for (i = 0; i < n_c; i++)
        detail[3 + i] = 0.0;
    for (i = 0; i < n; i++) {
        const double *d = details + DETAIL * i;
        int k = (int)d[4];
        if (k >= 0)
            detail[3 + k] += (d[1] - d[5]) * d[0];
    }
    return 0;
}

/* inputs: state, tau, carriages */
void cdpr_force_rates(const double *plant, const double *detail, const double *inputs, double *rates)
{
    int n = (int)plant[0], n_c = (int)plant[1], i;
    const double *state = inputs, *tau = state + 6 + 2 * n, *carriages = tau + n;
    double r = plant[7], stiffness = plant[8], damping = plant[9];
    double ax = detail[0], ay = detail[1], angular = detail[2], omega = state[5];
    const double *details = detail + 3 + n_c;
    for (i = 0; i < n_c; i++)
        rates[i] = 0.0;
    for (i = 0; i < n; i++) {
        const double *d = details + DETAIL * i;
        const double *cable = plant + HEADER + CABLE * i;
        double tension = d[0], ux = d[1], uy = d[2], arm = d[3], sd = d[5], transverse = d[6];
        double tangent = d[7], along = d[8], stretch = d[9], unstretched = d[10], stretch_rate = d[11];
        double j = cable[9], b = cable[10], alpha_rate = state[6 + n + i];
        int k = (int)d[4];
        double entry, rate;
        if (k < 0)
            continue;
        entry = ux - sd;
        rate = -uy * transverse / tangent * tension;
        if (tension > 0.0) {
            double alpha_acc = (tau[i] - b * alpha_rate - r * tension) / j;
            double length_acc = (ux * ax + uy * ay + arm * angular - entry * carriages[2 * n_c + k]
                                 + transverse * transverse / tangent - along * omega * omega);
            rate += entry * (stiffness / unstretched * (stretch_rate + stretch * r * alpha_rate / unstretched)
                             + damping * (length_acc + r * alpha_acc));
        }
        rates[k] += rate;
    }
}

/* inputs: h, lag, state, tau, carriages; detail: cable_state's at the step's start, or NULL */
int cdpr_plant_step(const double *plant, const double *inputs, const double *detail, double *out)
{
    int n = (int)plant[0], n_c = (int)plant[1], size = 7 + 2 * n, i;
    double h = inputs[0], lag = inputs[1];
    const double *state = inputs + 2, *tau = state + 6 + 2 * n, *carriages = tau + n;
    double y0[size], y[size], k1[size], k2[size], k3[size], k4[size], acc[3 + n];
    double *k[4] = {k1, k2, k3, k4};
    double half = 0.5 * h, sixth;
    int stage;
    for (i = 0; i < size - 1; i++)
        y0[i] = state[i];
    y0[size - 1] = lag;
    if (detail == NULL) {
        if (derivative(plant, y0, tau, carriages, k1, acc))
            return 1;
    } else {
        /* the cable state holds the first stage but for the motors, which take the torques */
        const double *details = detail + 3 + n_c;
        double r = plant[7];
        k1[0] = y0[3]; k1[1] = y0[4]; k1[2] = y0[5];
        k1[3] = detail[0]; k1[4] = detail[1]; k1[5] = detail[2];
        for (i = 0; i < n; i++) {
            const double *cable = plant + HEADER + CABLE * i;
            double w = y0[6 + n + i];
            k1[6 + i] = w;
            k1[6 + n + i] = (tau[i] - cable[10] * w - r * details[DETAIL * i]) / cable[9];
        }
        k1[size - 1] = 1.0;
    }
    for (stage = 1; stage < 4; stage++) {
        double step = stage < 3 ? half : h;
        for (i = 0; i < size; i++)
            y[i] = y0[i] + step * k[stage - 1][i];
        if (derivative(plant, y, tau, carriages, k[stage], acc))
            return 1;
    }
    sixth = h / 6.0;
    for (i = 0; i < size - 1; i++)
        out[i] = y0[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}
