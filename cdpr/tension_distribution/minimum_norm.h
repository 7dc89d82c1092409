/* The bounded minimum-norm distribution (minimum_norm.c): their declarations; the constants and array
 * layouts they use are layout.h's. */
#ifndef CDPR_TENSION_DISTRIBUTION_MINIMUM_NORM_H
#define CDPR_TENSION_DISTRIBUTION_MINIMUM_NORM_H

#include "layout.h"

/* tension_distribution(): `forces` (n) and their active set in `pattern` (n) for the structure matrix
 * `structure` (rows x n, row after row), the wrench `wrench` (rows) and the bounds `lo`, `hi` (n); `hint`
 * the previous active set or NULL. Returns 0, with SATURATED set when no bounded forces give the
 * wrench (the forces then those of the nearest producible wrench) and HINTED when the active set is
 * the hint (`pattern` then not written). */
int cdpr_tension_distribution(int rows, int n, const double *structure, const double *wrench, const double *lo,
                              const double *hi, int n_sets, const signed char *sets, const signed char *hint,
                              double *forces, signed char *pattern);

#endif
