/* The split plant (cdpr/rigid_body/split.py) on typed doubles: the cables' accelerations (_evaluate),
 * cable_state, force_rates and plant_step (RK4).
 *
 * Every expression keeps the operand order of the plain-float Python, so that with IEEE doubles
 * (no contraction, no fast-math) and the same libm the results agree with it to the last bits.
 *
 * Every array is laid out as layout.h says (written from cdpr/rigid_body/layout.py, which the binding
 * packs by): a plant is PLANT, a cable state ("detail") CABLE_STATE, each kernel takes its inputs in
 * one array (one copy from Python). Kernels return 0, or DOMAIN_ERROR where the plain-float code raises
 * (a cable on its pulley, behind its run, wound in whole; an infinite angle): the binding then runs
 * that code for its exception. */
#include <math.h>
#include <stddef.h>

#include "kernels.h"

#define CABLE CDPR_SPLIT_CABLE_SIZE
#define DETAIL CDPR_SPLIT_DETAIL_SIZE
#define DOMAIN_ERROR CDPR_SPLIT_DOMAIN_ERROR

/* Plant and cable fields, by name. */
#define PLANT(field) plant[CDPR_SPLIT_PLANT_##field]
#define CABLE_OF(plant, i) ((plant) + CDPR_SPLIT_PLANT_CABLES + CABLE * (i))

/* accelerations of the end-effector (acc[0..2]) and motors (acc[3..3+n]) at `state` (STATE), s seconds
 * into a step; the cables of the cable state (DETAIL each) when `details` is not NULL */
static int evaluate(const double *plant, const double *state, const double *tau, double s,
                    const double *carriages, double *acc, double *details)
{
    int n = (int)PLANT(N), n_c = (int)PLANT(N_C);
    double mass = PLANT(MASS), inertia = PLANT(INERTIA);
    double radius = PLANT(PULLEY_RADIUS), r = PLANT(DRUM_RADIUS);
    double stiffness = PLANT(AXIAL_STIFFNESS), damping = PLANT(AXIAL_DAMPING);
    double radius2 = radius * radius;
    double x = state[CDPR_SPLIT_STATE_POSE], y = state[CDPR_SPLIT_STATE_POSE + 1];
    double delta = state[CDPR_SPLIT_STATE_POSE + 2];
    double vx = state[CDPR_SPLIT_STATE_RATES], vy = state[CDPR_SPLIT_STATE_RATES + 1];
    double omega = state[CDPR_SPLIT_STATE_RATES + 2];
    const double *alphas = state + CDPR_SPLIT_STATE_ALPHA, *alpha_rates = state + CDPR_SPLIT_STATE_ALPHA_DOT(n);
    const double *x_c = carriages + CDPR_SPLIT_CARRIAGES_X_C, *v_c = carriages + CDPR_SPLIT_CARRIAGES_V_C(n_c);
    const double *a_c = carriages + CDPR_SPLIT_CARRIAGES_A_C(n_c);
    double half = 0.5 * s;
    double fx = PLANT(GRAVITY_X), fy = PLANT(GRAVITY_Y), moment = 0.0;
    double c, si;
    int i;
    if (isinf(delta))            /* Python's math.cos refuses an infinity */
        return DOMAIN_ERROR;
    c = cos(delta);
    si = sin(delta);
    for (i = 0; i < n; i++) {
        const double *cable = CABLE_OF(plant, i);
        int k = (int)cable[CDPR_SPLIT_CABLE_CARRIAGE];
        double px = cable[CDPR_SPLIT_CABLE_PULLEY_X], py = cable[CDPR_SPLIT_CABLE_PULLEY_Y];
        double wx = cable[CDPR_SPLIT_CABLE_WINCH_X], sd = cable[CDPR_SPLIT_CABLE_RUN_DIRECTION];
        double side = cable[CDPR_SPLIT_CABLE_RUN_SIDE];
        double bx = cable[CDPR_SPLIT_CABLE_DISTAL_X], by = cable[CDPR_SPLIT_CABLE_DISTAL_Y];
        double l0 = cable[CDPR_SPLIT_CABLE_UNSTRETCHED0], j = cable[CDPR_SPLIT_CABLE_INERTIA];
        double b = cable[CDPR_SPLIT_CABLE_MOTOR_DAMPING];
        double alpha = alphas[i], alpha_rate = alpha_rates[i];
        double position = 0.0, vc = 0.0;
        double rbx, rby, cx, dx, dy, d2, tangent2, tangent, length, ux, uy, ddx, ddy;
        double unstretched, stretch, stretch_rate, tension, arm;
        if (k >= 0) {
            double xc = x_c[k], v = v_c[k], a = a_c[k];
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
        if (!(tangent2 > CDPR_SPLIT_ON_PULLEY))
            return DOMAIN_ERROR;
        tangent = sqrt(tangent2);
        length = sd * (cx - wx) + tangent;
        if (radius > 0.0) {
            double sdx = sd * dx, ndy = side * dy, wrap, turn;
            wrap = atan2(radius * sdx - tangent * ndy, tangent * sdx + radius * ndy);
            if (wrap < 0.0)
                return DOMAIN_ERROR;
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
            return DOMAIN_ERROR;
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
            d[CDPR_SPLIT_DETAIL_TENSION] = tension;
            d[CDPR_SPLIT_DETAIL_UX] = ux;
            d[CDPR_SPLIT_DETAIL_UY] = uy;
            d[CDPR_SPLIT_DETAIL_ARM] = arm;
            d[CDPR_SPLIT_DETAIL_CARRIAGE] = k;
            d[CDPR_SPLIT_DETAIL_RUN_DIRECTION] = sd;
            d[CDPR_SPLIT_DETAIL_TRANSVERSE] = ux * ddy - uy * ddx;
            d[CDPR_SPLIT_DETAIL_TANGENT] = tangent;
            d[CDPR_SPLIT_DETAIL_ALONG] = ux * rbx + uy * rby;
            d[CDPR_SPLIT_DETAIL_STRETCH] = stretch;
            d[CDPR_SPLIT_DETAIL_UNSTRETCHED] = unstretched;
            d[CDPR_SPLIT_DETAIL_STRETCH_RATE] = stretch_rate;
            d[CDPR_SPLIT_DETAIL_LENGTH] = length;
        }
    }
    acc[0] = fx / mass;
    acc[1] = fy / mass;
    acc[2] = moment / inertia;
    return 0;
}

/* derivative of the state with s appended (at STATE_SIZE), as split.plant_derivative */
static int derivative(const double *plant, const double *state, const double *tau,
                      const double *carriages, double *rate, double *acc)
{
    int n = (int)PLANT(N), i;
    if (evaluate(plant, state, tau, state[CDPR_SPLIT_STATE_SIZE(n)], carriages, acc, NULL))
        return DOMAIN_ERROR;
    for (i = 0; i < 3; i++) {
        rate[CDPR_SPLIT_STATE_POSE + i] = state[CDPR_SPLIT_STATE_RATES + i];
        rate[CDPR_SPLIT_STATE_RATES + i] = acc[i];
    }
    for (i = 0; i < n; i++) {
        rate[CDPR_SPLIT_STATE_ALPHA + i] = state[CDPR_SPLIT_STATE_ALPHA_DOT(n) + i];
        rate[CDPR_SPLIT_STATE_ALPHA_DOT(n) + i] = acc[3 + i];
    }
    rate[CDPR_SPLIT_STATE_SIZE(n)] = 1.0;
    return 0;
}

int cdpr_split_cable_state(const double *plant, const double *inputs, double *detail)
{
    int n = (int)PLANT(N), n_c = (int)PLANT(N_C), i;
    double lag = inputs[CDPR_SPLIT_CABLE_STATE_INPUTS_LAG];
    const double *state = inputs + CDPR_SPLIT_CABLE_STATE_INPUTS_STATE;
    const double *carriages = inputs + CDPR_SPLIT_CABLE_STATE_INPUTS_CARRIAGES(n);
    double acc[3 + n], tau[n];
    double *details = detail + CDPR_SPLIT_CABLE_STATE_CABLES(n_c), *forces = detail + CDPR_SPLIT_CABLE_STATE_FORCES;
    for (i = 0; i < n; i++)
        tau[i] = 0.0;
    if (evaluate(plant, state, tau, lag, carriages, acc, details))
        return DOMAIN_ERROR;
    for (i = 0; i < 3; i++)
        detail[CDPR_SPLIT_CABLE_STATE_ACCELERATIONS + i] = acc[i];
    for (i = 0; i < n_c; i++)
        forces[i] = 0.0;
    for (i = 0; i < n; i++) {
        const double *d = details + DETAIL * i;
        int k = (int)d[CDPR_SPLIT_DETAIL_CARRIAGE];
        if (k >= 0)
            forces[k] += (d[CDPR_SPLIT_DETAIL_UX] - d[CDPR_SPLIT_DETAIL_RUN_DIRECTION])
                         * d[CDPR_SPLIT_DETAIL_TENSION];
    }
    return 0;
}

void cdpr_split_force_rates(const double *plant, const double *detail, const double *inputs, double *rates)
{
    int n = (int)PLANT(N), n_c = (int)PLANT(N_C), i;
    const double *state = inputs + CDPR_SPLIT_FORCE_RATE_INPUTS_STATE;
    const double *tau = inputs + CDPR_SPLIT_FORCE_RATE_INPUTS_TAU(n);
    const double *a_c = inputs + CDPR_SPLIT_FORCE_RATE_INPUTS_CARRIAGES(n) + CDPR_SPLIT_CARRIAGES_A_C(n_c);
    double r = PLANT(DRUM_RADIUS), stiffness = PLANT(AXIAL_STIFFNESS), damping = PLANT(AXIAL_DAMPING);
    const double *accelerations = detail + CDPR_SPLIT_CABLE_STATE_ACCELERATIONS;
    double ax = accelerations[0], ay = accelerations[1], angular = accelerations[2];
    double omega = state[CDPR_SPLIT_STATE_RATES + 2];
    const double *details = detail + CDPR_SPLIT_CABLE_STATE_CABLES(n_c);
    for (i = 0; i < n_c; i++)
        rates[i] = 0.0;
    for (i = 0; i < n; i++) {
        const double *d = details + DETAIL * i;
        const double *cable = CABLE_OF(plant, i);
        double tension = d[CDPR_SPLIT_DETAIL_TENSION], ux = d[CDPR_SPLIT_DETAIL_UX], uy = d[CDPR_SPLIT_DETAIL_UY];
        double arm = d[CDPR_SPLIT_DETAIL_ARM], sd = d[CDPR_SPLIT_DETAIL_RUN_DIRECTION];
        double transverse = d[CDPR_SPLIT_DETAIL_TRANSVERSE], tangent = d[CDPR_SPLIT_DETAIL_TANGENT];
        double along = d[CDPR_SPLIT_DETAIL_ALONG], stretch = d[CDPR_SPLIT_DETAIL_STRETCH];
        double unstretched = d[CDPR_SPLIT_DETAIL_UNSTRETCHED], stretch_rate = d[CDPR_SPLIT_DETAIL_STRETCH_RATE];
        double j = cable[CDPR_SPLIT_CABLE_INERTIA], b = cable[CDPR_SPLIT_CABLE_MOTOR_DAMPING];
        double alpha_rate = state[CDPR_SPLIT_STATE_ALPHA_DOT(n) + i];
        int k = (int)d[CDPR_SPLIT_DETAIL_CARRIAGE];
        double entry, rate;
        if (k < 0)
            continue;
        entry = ux - sd;
        rate = -uy * transverse / tangent * tension;
        if (tension > 0.0) {
            double alpha_acc = (tau[i] - b * alpha_rate - r * tension) / j;
            double length_acc = (ux * ax + uy * ay + arm * angular - entry * a_c[k]
                                 + transverse * transverse / tangent - along * omega * omega);
            rate += entry * (stiffness / unstretched * (stretch_rate + stretch * r * alpha_rate / unstretched)
                             + damping * (length_acc + r * alpha_acc));
        }
        rates[k] += rate;
    }
}

int cdpr_split_plant_step(const double *plant, const double *inputs, const double *detail, double *out)
{
    int n = (int)PLANT(N), n_c = (int)PLANT(N_C), states = CDPR_SPLIT_STATE_SIZE(n), size = states + 1, i;
    double h = inputs[CDPR_SPLIT_STEP_INPUTS_H], lag = inputs[CDPR_SPLIT_STEP_INPUTS_LAG];
    const double *state = inputs + CDPR_SPLIT_STEP_INPUTS_STATE, *tau = inputs + CDPR_SPLIT_STEP_INPUTS_TAU(n);
    const double *carriages = inputs + CDPR_SPLIT_STEP_INPUTS_CARRIAGES(n);
    double y0[size], y[size], k1[size], k2[size], k3[size], k4[size], acc[3 + n];
    double *k[4] = {k1, k2, k3, k4};
    double half = 0.5 * h, sixth;
    int stage;
    for (i = 0; i < states; i++)
        y0[i] = state[i];
    y0[states] = lag;
    if (detail == NULL) {
        if (derivative(plant, y0, tau, carriages, k1, acc))
            return DOMAIN_ERROR;
    } else {
        /* the cable state holds the first stage but for the motors, which take the torques */
        const double *details = detail + CDPR_SPLIT_CABLE_STATE_CABLES(n_c);
        double r = PLANT(DRUM_RADIUS);
        for (i = 0; i < 3; i++) {
            k1[CDPR_SPLIT_STATE_POSE + i] = y0[CDPR_SPLIT_STATE_RATES + i];
            k1[CDPR_SPLIT_STATE_RATES + i] = detail[CDPR_SPLIT_CABLE_STATE_ACCELERATIONS + i];
        }
        for (i = 0; i < n; i++) {
            const double *cable = CABLE_OF(plant, i);
            double w = y0[CDPR_SPLIT_STATE_ALPHA_DOT(n) + i];
            k1[CDPR_SPLIT_STATE_ALPHA + i] = w;
            k1[CDPR_SPLIT_STATE_ALPHA_DOT(n) + i] = (tau[i] - cable[CDPR_SPLIT_CABLE_MOTOR_DAMPING] * w
                                                    - r * details[DETAIL * i + CDPR_SPLIT_DETAIL_TENSION])
                                                   / cable[CDPR_SPLIT_CABLE_INERTIA];
        }
        k1[states] = 1.0;
    }
    for (stage = 1; stage < 4; stage++) {
        double step = stage < 3 ? half : h;
        for (i = 0; i < size; i++)
            y[i] = y0[i] + step * k[stage - 1][i];
        if (derivative(plant, y, tau, carriages, k[stage], acc))
            return DOMAIN_ERROR;
    }
    sixth = h / 6.0;
    for (i = 0; i < states; i++)
        out[i] = y0[i] + sixth * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    return 0;
}
