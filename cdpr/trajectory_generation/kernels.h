/* The trajectory generator's kernels (kernels.c): their declarations; the constants and array layouts they
 * use are layout.h's. */
#ifndef CDPR_TRAJECTORY_KERNELS_H
#define CDPR_TRAJECTORY_KERNELS_H

#include "layout.h"

/* reference(): `out` (REFERENCE) of `plan` (PLAN) at time t (s). */
int cdpr_trajectory_reference(const double *plan, double t, double *out);

/* accelerations(): `out` (ACCELERATIONS) of `plan` (PLAN) at time t (s). */
int cdpr_trajectory_accelerations(const double *plan, double t, double *out);

#endif
