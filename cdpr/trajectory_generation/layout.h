/* Generated from layout.py beside this file by `python -m cdpr.native.layout`: edit that, not this.
 *
 * Kernels of the trajectory generator's references (cdpr/trajectory_generation/kernels.c, the
 * twins of reference() and accelerations() of cdpr/trajectory_generation/plan.py). Every array is laid out
 * as below; a kernel returns DOMAIN_ERROR where the plain-float code raises, else 0.
 */
#ifndef CDPR_TRAJECTORY_H
#define CDPR_TRAJECTORY_H

#define CDPR_TRAJECTORY_DOMAIN_ERROR 1

/* plan: n_segments, intervals, n_c, n, starts[n_segments], durations[n_segments], poses[3 n_segments],
 * delta_poses[3 n_segments], coefficients[...] */
#define CDPR_TRAJECTORY_PLAN_N_SEGMENTS 0
#define CDPR_TRAJECTORY_PLAN_INTERVALS 1
#define CDPR_TRAJECTORY_PLAN_N_C 2
#define CDPR_TRAJECTORY_PLAN_N 3
#define CDPR_TRAJECTORY_PLAN_STARTS 4
#define CDPR_TRAJECTORY_PLAN_DURATIONS(n_segments) (4 + (n_segments))
#define CDPR_TRAJECTORY_PLAN_POSES(n_segments) (4 + 2 * (n_segments))
#define CDPR_TRAJECTORY_PLAN_DELTA_POSES(n_segments) (4 + 5 * (n_segments))
#define CDPR_TRAJECTORY_PLAN_COEFFICIENTS(n_segments) (4 + 8 * (n_segments))

/* reference: pose[3], pose_rate[3], carriages[n_c], tensions[n], alpha[n], alpha_rate[n] */
#define CDPR_TRAJECTORY_REFERENCE_POSE 0
#define CDPR_TRAJECTORY_REFERENCE_POSE_RATE 3
#define CDPR_TRAJECTORY_REFERENCE_CARRIAGES 6
#define CDPR_TRAJECTORY_REFERENCE_TENSIONS(n_c) (6 + (n_c))
#define CDPR_TRAJECTORY_REFERENCE_ALPHA(n_c, n) (6 + (n_c) + (n))
#define CDPR_TRAJECTORY_REFERENCE_ALPHA_RATE(n_c, n) (6 + (n_c) + 2 * (n))
#define CDPR_TRAJECTORY_REFERENCE_SIZE(n_c, n) (6 + (n_c) + 3 * (n))

/* accelerations: pose[3], alpha[n] */
#define CDPR_TRAJECTORY_ACCELERATIONS_POSE 0
#define CDPR_TRAJECTORY_ACCELERATIONS_ALPHA 3
#define CDPR_TRAJECTORY_ACCELERATIONS_SIZE(n) (3 + (n))

#endif
