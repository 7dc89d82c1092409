/* PIDOffset (fmus/controllers/pid_offset.py, cdpr/pid_offset.py): a joint PID per motor plus the offset of
 * paper B's eq. 18 in one of three readings, as a 1 ms digital controller: derivative on the measured
 * rate (optionally through a first-order lag), conditional integration while the torque is clamped, and
 * the integral preloaded so that the loop starts in the generator's static equilibrium. */
#include <math.h>

#include "native.h"

typedef struct {
    int integrated, filtering;            /* integrals, filtered: 0 while None (before the first sample) */
    double integrals[N_CABLES], filtered[N_CABLES];
    /* the last sample: errors, rates, derivative, integrals, unclamped torques */
    double errors[N_CABLES], rates[N_CABLES], derivative[N_CABLES], held[N_CABLES], unclamped[N_CABLES];
} State;

size_t model_state_size(void)
{
    return sizeof(State);
}

int model_initialize(Instance *c)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    if (v->feedforward < 0 || v->feedforward > 2)
        return native_refuse(c, "parameter feedforward = %d is not a reading of the offset: 0 for r_w T_o* on every "
                                "motor, eq. 19 as printed; 1 for r_w T_i*(t) per motor, the static tensions of the "
                                "trajectory generator; 2 for r_w T_i*(t) + J alpha_i*'' + b_m alpha_i*' per motor, "
                                "reading 1 plus the motor model along the joint reference", v->feedforward);
    if (native_require_below(c, VR_tau_min, VR_tau_max))
        return REFUSED;
    double smallest = v->Ki[0];
    for (int i = 1; i < N_CABLES; i++)
        smallest = v->Ki[i] < smallest ? v->Ki[i] : smallest;
    if (v->preload && smallest <= 0.0)
        return native_refuse(c, "preload needs Ki > 0 on every motor: the integral holds the static torques");
    s->integrated = s->filtering = 0;
    return 0;
}

int model_evaluate(Instance *c)
{
    State *s = c->state;
    Variables *v = &c->values.v;
    int saturated = 0;
    for (int i = 0; i < N_CABLES; i++) {
        double held, offset;
        if (s->integrated)
            s->held[i] = s->integrals[i];
        else if (v->preload) {                       /* preloaded_integrals: r_w (T_i* - T_o,i) / K_i */
            held = v->feedforward == 0 ? v->T_offset : v->T_ref[i];
            s->held[i] = v->r_w * (v->T_ref[i] - held) / v->Ki[i];
        } else
            s->held[i] = 0.0;
        s->errors[i] = v->alpha_ref[i] - v->alpha[i];
        s->rates[i] = v->alpha_dot_ref[i] - v->alpha_dot[i];
        s->derivative[i] = v->T_f > 0.0 && s->filtering ? s->filtered[i] : s->rates[i];
        if (v->feedforward == 0)                     /* offset_torques */
            offset = v->r_w * v->T_offset;
        else if (v->feedforward == 1)
            offset = v->r_w * v->T_ref[i];
        else
            offset = v->r_w * v->T_ref[i] + v->J[i] * v->alpha_ddot_ref[i] + v->b_m[i] * v->alpha_dot_ref[i];
        double t = v->Kp[i] * s->errors[i] + v->Kd[i] * s->derivative[i] + v->Ki[i] * s->held[i] + offset;
        s->unclamped[i] = t;                         /* pid_torques */
        v->tau[i] = t < v->tau_min ? v->tau_min : t > v->tau_max ? v->tau_max : t;
        saturated |= t < v->tau_min || t > v->tau_max;
    }
    v->saturated = saturated;
    return 0;
}

int model_step(Instance *c, double t, double h)
{
    State *s = c->state;
    const Variables *v = &c->values.v;
    (void)t;
    if (native_refresh(c))                     /* the sample of the inputs set, whether or not the host read it */
        return REFUSED;
    for (int i = 0; i < N_CABLES; i++) {       /* integrate: frozen while clamped and driven further out */
        double e = s->errors[i], u = s->unclamped[i];
        s->integrals[i] = (u > v->tau_max && e > 0.0) || (u < v->tau_min && e < 0.0) ? s->held[i] : s->held[i] + h * e;
    }
    s->integrated = 1;
    if (v->T_f > 0.0) {                        /* filter_rates: exact for rates held over the sample */
        double decay = exp(-h / v->T_f);
        for (int i = 0; i < N_CABLES; i++)
            s->filtered[i] = s->rates[i] + (s->derivative[i] - s->rates[i]) * decay;
        s->filtering = 1;
    }
    return 0;
}
