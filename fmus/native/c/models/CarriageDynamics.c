/* CarriageDynamics (fmus/plant/carriage_dynamics.py): k passive carriages, m_c x'' + b_c x' = F along
 * their guides, the force a first-order hold F + (dF/dt) s over a step, solved exactly
 * (cdpr/rigid_body/split.py: carriage_coefficients, carriage_step), operation for operation. */
#include <math.h>
#include <stdio.h>

#include "native.h"

#define COEFFICIENTS 9        /* decay, v_force, v_rate, x_velocity, x_force, x_rate, h, mass, beta */

typedef struct {
    double x[N_CARRIAGES], v[N_CARRIAGES], a[N_CARRIAGES];   /* positions, velocities, accelerations */
    double step;                                            /* the step the coefficients are for, 0: none */
    double coefficients[N_CARRIAGES][COEFFICIENTS];
} State;

size_t model_state_size(void)
{
    return sizeof(State);
}

/* _phi(z): phi_1, phi_2, phi_3 of z, by their series near 0 where the closed forms cancel */
static void phi(double z, double *out)
{
    static const double FACTORIAL[3] = {1.0, 2.0, 6.0};
    if (fabs(z) < 0.5) {
        for (int k = 1; k <= 3; k++) {
            double term = 1.0 / FACTORIAL[k - 1], total = 0.0;
            for (int j = 0; j < 24; j++) {
                total += term;
                term *= z / (double)(j + k + 1);
            }
            out[k - 1] = total;
        }
        return;
    }
    double e = expm1(z);
    out[0] = e / z;
    out[1] = (e - z) / (z * z);
    out[2] = (e - z - 0.5 * z * z) / pow(z, 3.0);
}

/* carriage_coefficients(h, mass, damping) */
static void carriage_coefficients(double h, double mass, double damping, double *c)
{
    double beta = damping / mass, p[3];
    phi(-beta * h, p);
    c[0] = 1.0 - beta * h * p[0];
    c[1] = h * p[0] / mass;
    c[2] = h * h * p[1] / mass;
    c[3] = h * p[0];
    c[4] = h * h * p[1] / mass;
    c[5] = pow(h, 3.0) * p[2] / mass;
    c[6] = h, c[7] = mass, c[8] = beta;
}

/* _check_limits: a carriage past its guide limit, at the start (t NAN) or at t */
static int check_limits(Instance *c, const State *s, double t)
{
    const Variables *v = &c->values.v;
    char when[64] = "at the start";
    if (!isnan(t))
        snprintf(when, sizeof when, "at t = %.6g s", t);
    for (int k = 0; k < N_CARRIAGES; k++) {
        if (s->x[k] < v->x_min[k])
            return native_refuse(c, "the %s carriage at x = %.6g m is past its guide limit x_min[%d] = %g m %s",
                                 CARRIAGE_NAMES[k], s->x[k], k + 1, v->x_min[k], when);
        if (s->x[k] > v->x_max[k])
            return native_refuse(c, "the %s carriage at x = %.6g m is past its guide limit x_max[%d] = %g m %s",
                                 CARRIAGE_NAMES[k], s->x[k], k + 1, v->x_max[k], when);
    }
    return 0;
}

int model_initialize(Instance *c)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    for (int k = 0; k < N_CARRIAGES; k++)
        if (!(v->x_min[k] < v->x_max[k]))
            return native_refuse(c, "guide limits of the %s carriage: x_min[%d] = %g m must be below x_max[%d] = %g m",
                                 CARRIAGE_NAMES[k], k + 1, v->x_min[k], k + 1, v->x_max[k]);
    for (int k = 0; k < N_CARRIAGES; k++)
        s->x[k] = v->x_c0[k], s->v[k] = 0.0, s->a[k] = 0.0;
    s->step = 0.0;
    return check_limits(c, s, NAN);
}

int model_evaluate(Instance *c)
{
    const State *s = c->state;
    Variables *v = &c->values.v;
    for (int k = 0; k < N_CARRIAGES; k++)
        v->x_c[k] = s->x[k], v->v_c[k] = s->v[k], v->a_c[k] = s->a[k];
    v->t_c = c->values.time;
    return 0;
}

int model_step(Instance *c, double t, double h)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    double next[3 * N_CARRIAGES];
    fmi2ValueReference published[3 * N_CARRIAGES];
    if (s->step != h) {
        for (int k = 0; k < N_CARRIAGES; k++)
            carriage_coefficients(h, v->m_c[k], v->b_c[k], s->coefficients[k]);
        s->step = h;
    }
    for (int k = 0; k < N_CARRIAGES; k++) {
        const double *q = s->coefficients[k];
        double force = v->F_c[k], rate = v->first_order_hold ? v->dF_c[k] : 0.0;
        double velocity = s->v[k] * q[0] + force * q[1] + rate * q[2];
        next[k] = s->x[k] + s->v[k] * q[3] + force * q[4] + rate * q[5];
        next[N_CARRIAGES + k] = velocity;
        next[2 * N_CARRIAGES + k] = v->first_order_hold ? (force + rate * q[6]) / q[7] - q[8] * velocity : 0.0;
        published[k] = VR_x_c + k, published[N_CARRIAGES + k] = VR_v_c + k, published[2 * N_CARRIAGES + k] = VR_a_c + k;
    }
    if (native_finite_state(c, next, published, 3 * N_CARRIAGES))
        return REFUSED;
    for (int k = 0; k < N_CARRIAGES; k++)
        s->x[k] = next[k], s->v[k] = next[N_CARRIAGES + k], s->a[k] = next[2 * N_CARRIAGES + k];
    return check_limits(c, s, t + h);
}
