/* Paper B's trajectory references (cdpr/trajectory_generation.py reference and accelerations) on typed
 * doubles, with the operand order of the plain-float Python.
 *
 * A plan is one flat array, packed by cdpr/native/trajectory.py:
 *   [n_segments, intervals, n_carriages, n_cables, starts[n_segments], durations[n_segments],
 *    poses[3 n_segments], delta_poses[3 n_segments], then per segment, per interval, per quantity
 *    (carriages, tensions, joint angles) the cubic's 4 coefficients, highest power first]
 * cdpr_reference writes pose (3), pose rate (3), carriages, tensions, joint angles, joint rates;
 * cdpr_accelerations the pose's acceleration (3) and the joint angles'. */

#define HEADER 4

/* trajectory_generation._sample: the segment, sigma, its rate and acceleration, the interval j, u;
 * 0, or 1 where the time gives no interval (NaN): Python's int() refuses it */
static int sample(const double *plan, double t, int *index, double *sigma, double *rate, double *acceleration,
                  int *j, double *u)
{
    int n_segments = (int)plan[0], n = (int)plan[1];
    const double *starts = plan + HEADER, *durations = starts + n_segments;
    double duration, tau;
    int lo = 0, hi = n_segments;
    /* bisect.bisect_right(starts, t) - 1, at least 0 */
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (t < starts[mid])
            hi = mid;
        else
            lo = mid + 1;
    }
    *index = lo - 1 > 0 ? lo - 1 : 0;
    duration = durations[*index];
    tau = (t - starts[*index]) / duration;
    if (tau <= 0.0) {
        *sigma = 0.0;
        *rate = 0.0;
        *acceleration = 0.0;
    } else if (tau >= 1.0) {
        *sigma = 1.0;
        *rate = 0.0;
        *acceleration = 0.0;
    } else {
        double tau2 = tau * tau;
        *sigma = tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
        *rate = 30.0 * tau2 * (1.0 + tau * (-2.0 + tau)) / duration;
        *acceleration = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)) / (duration * duration);
    }
    if (*sigma != *sigma)
        return 1;
    *j = (int)(*sigma * n);
    if (*j > n - 1)
        *j = n - 1;
    *u = *sigma - (double)*j / (double)n;
    return 0;
}

/* the interval's coefficients, of every quantity */
static const double *coefficients_of(const double *plan, int index, int j)
{
    int n_segments = (int)plan[0], n = (int)plan[1], quantities = (int)plan[2] + 2 * (int)plan[3];
    return plan + HEADER + 8 * n_segments + 4 * quantities * ((long)n * index + j);
}

int cdpr_reference(const double *plan, double t, double *out)
{
    int n_segments = (int)plan[0], n_c = (int)plan[2], n_cables = (int)plan[3];
    int quantities = n_c + 2 * n_cables;
    const double *poses = plan + HEADER + 2 * n_segments, *deltas = poses + 3 * n_segments;
    const double *coefficients, *pose, *delta;
    double sigma, rate, acceleration, u;
    int index, j, q;
    if (sample(plan, t, &index, &sigma, &rate, &acceleration, &j, &u))
        return 1;
    coefficients = coefficients_of(plan, index, j);
    pose = poses + 3 * index;
    delta = deltas + 3 * index;
    for (q = 0; q < 3; q++) {
        out[q] = pose[q] + sigma * delta[q];
        out[3 + q] = rate * delta[q];
    }
    for (q = 0; q < quantities; q++) {
        const double *c = coefficients + 4 * q;
        out[6 + q] = ((c[0] * u + c[1]) * u + c[2]) * u + c[3];
    }
    for (q = 0; q < n_cables; q++) {
        const double *c = coefficients + 4 * (n_c + n_cables + q);
        out[6 + quantities + q] = rate * ((3.0 * c[0] * u + 2.0 * c[1]) * u + c[2]);
    }
    return 0;
}

int cdpr_accelerations(const double *plan, double t, double *out)
{
    int n_segments = (int)plan[0], n_c = (int)plan[2], n_cables = (int)plan[3];
    const double *deltas = plan + HEADER + 5 * n_segments;
    const double *coefficients, *delta;
    double sigma, rate, acceleration, u;
    int index, j, q;
    if (sample(plan, t, &index, &sigma, &rate, &acceleration, &j, &u))
        return 1;
    coefficients = coefficients_of(plan, index, j);
    delta = deltas + 3 * index;
    for (q = 0; q < 3; q++)
        out[q] = acceleration * delta[q];
    for (q = 0; q < n_cables; q++) {
        const double *c = coefficients + 4 * (n_c + n_cables + q);
        out[3 + q] = acceleration * ((3.0 * c[0] * u + 2.0 * c[1]) * u + c[2]) + rate * rate * (6.0 * c[0] * u + 2.0 * c[1]);
    }
    return 0;
}
