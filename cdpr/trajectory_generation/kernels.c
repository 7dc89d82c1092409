/* The trajectory generator's references (reference() and accelerations() of
 * cdpr/trajectory_generation/plan.py) on typed doubles, with the operand order of the plain-float Python.
 *
 * Every array is laid out as layout.h says (written from cdpr/trajectory_generation/layout.py, which the
 * binding packs by): a plan is PLAN, whose coefficients are, per segment, per interval, per quantity
 * (carriages, tensions, joint angles), the cubic's 4 coefficients, highest power first. */
#include "kernels.h"

#define PLAN(field) plan[CDPR_TRAJECTORY_PLAN_##field]
#define DOMAIN_ERROR CDPR_TRAJECTORY_DOMAIN_ERROR

/* What plan._sample gives at a time: the segment's start pose, its change and the coefficients of the
 * sigma interval j, sigma, its rate and acceleration, and u = sigma - sigma_j. */
typedef struct {
    const double *pose, *delta, *coefficients;
    double sigma, rate, acceleration, u;
} Sample;

/* plan._sample: 0, or DOMAIN_ERROR where the time gives no interval (NaN): Python's int() refuses it */
static int sample(const double *plan, double t, Sample *at)
{
    int n_segments = (int)PLAN(N_SEGMENTS), n = (int)PLAN(INTERVALS), quantities = (int)PLAN(N_C) + 2 * (int)PLAN(N);
    const double *starts = plan + CDPR_TRAJECTORY_PLAN_STARTS;
    const double *durations = plan + CDPR_TRAJECTORY_PLAN_DURATIONS(n_segments);
    double duration, tau;
    int lo = 0, hi = n_segments, index, j;
    /* bisect.bisect_right(starts, t) - 1, at least 0 */
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (t < starts[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    index = lo - 1 > 0 ? lo - 1 : 0;
    duration = durations[index];
    tau = (t - starts[index]) / duration;
    if (tau <= 0.0) {
        at->sigma = 0.0;
        at->rate = 0.0;
        at->acceleration = 0.0;
    } else if (tau >= 1.0) {
        at->sigma = 1.0;
        at->rate = 0.0;
        at->acceleration = 0.0;
    } else {
        double tau2 = tau * tau;
        at->sigma = tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        at->rate = 30.0 * tau2 * (1.0 + tau * (-2.0 + tau)) / duration;
        at->acceleration = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)) / (duration * duration);
    }
    if (at->sigma != at->sigma)
        return DOMAIN_ERROR;
    j = (int)(at->sigma * n);
    if (j > n - 1)
        j = n - 1;
    at->u = at->sigma - (double)j / (double)n;
    at->pose = plan + CDPR_TRAJECTORY_PLAN_POSES(n_segments) + 3 * index;
    at->delta = plan + CDPR_TRAJECTORY_PLAN_DELTA_POSES(n_segments) + 3 * index;
    at->coefficients = plan + CDPR_TRAJECTORY_PLAN_COEFFICIENTS(n_segments) + 4 * quantities * ((long)n * index + j);
    return 0;
}

int cdpr_trajectory_reference(const double *plan, double t, double *out)
{
    int n_c = (int)PLAN(N_C), n_cables = (int)PLAN(N), quantities = n_c + 2 * n_cables, q;
    double u;
    Sample at;
    if (sample(plan, t, &at))
        return DOMAIN_ERROR;
    u = at.u;
    for (q = 0; q < 3; q++) {
        out[CDPR_TRAJECTORY_REFERENCE_POSE + q] = at.pose[q] + at.sigma * at.delta[q];
        out[CDPR_TRAJECTORY_REFERENCE_POSE_RATE + q] = at.rate * at.delta[q];
    }
    /* carriages, tensions and joint angles follow each other in the coefficients as in the references */
    for (q = 0; q < quantities; q++) {
        const double *c = at.coefficients + 4 * q;
        out[CDPR_TRAJECTORY_REFERENCE_CARRIAGES + q] = ((c[0] * u + c[1]) * u + c[2]) * u + c[3];
    }
    for (q = 0; q < n_cables; q++) {
        const double *c = at.coefficients + 4 * (n_c + n_cables + q);
        out[CDPR_TRAJECTORY_REFERENCE_ALPHA_RATE(n_c, n_cables) + q]
            = at.rate * ((3.0 * c[0] * u + 2.0 * c[1]) * u + c[2]);
    }
    return 0;
}

int cdpr_trajectory_accelerations(const double *plan, double t, double *out)
{
    int n_c = (int)PLAN(N_C), n_cables = (int)PLAN(N), q;
    double u, rate;
    Sample at;
    if (sample(plan, t, &at))
        return DOMAIN_ERROR;
    u = at.u, rate = at.rate;
    for (q = 0; q < 3; q++)
        out[CDPR_TRAJECTORY_ACCELERATIONS_POSE + q] = at.acceleration * at.delta[q];
    for (q = 0; q < n_cables; q++) {
        const double *c = at.coefficients + 4 * (n_c + n_cables + q);
        out[CDPR_TRAJECTORY_ACCELERATIONS_ALPHA + q] = at.acceleration * ((3.0 * c[0] * u + 2.0 * c[1]) * u + c[2])
                                                       + rate * rate * (6.0 * c[0] * u + 2.0 * c[1]);
    }
    return 0;
}
