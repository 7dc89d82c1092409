/* Generated from layout.py beside this file by `python -m cdpr.native.layout`: edit that, not this.
 *
 * The bounded minimum-norm distribution of cdpr/tension_distribution/minimum_norm.py on typed
 * doubles (minimum_norm.c): forces f with A f = w within [lo, hi], ||f|| least, for a structure matrix A of
 * `rows` rows (1 to MAX_ROWS) and n columns, passed row after row. An active set holds a code per cable
 * (FREE, LOWER, UPPER); `sets` are the n_sets active sets of active_sets(n, rows), row after row.
 */
#ifndef CDPR_TENSION_DISTRIBUTION_H
#define CDPR_TENSION_DISTRIBUTION_H

#define CDPR_TENSION_DISTRIBUTION_FREE 0
#define CDPR_TENSION_DISTRIBUTION_LOWER (-1)
#define CDPR_TENSION_DISTRIBUTION_UPPER 1
#define CDPR_TENSION_DISTRIBUTION_MAX_ROWS 3
#define CDPR_TENSION_DISTRIBUTION_TOLERANCE 1e-12
#define CDPR_TENSION_DISTRIBUTION_DEGENERATE 1e-12
#define CDPR_TENSION_DISTRIBUTION_ASCENT_STEPS 30
#define CDPR_TENSION_DISTRIBUTION_ASCENT_HALVINGS 30
#define CDPR_TENSION_DISTRIBUTION_SATURATED 1
#define CDPR_TENSION_DISTRIBUTION_HINTED 2

#endif
