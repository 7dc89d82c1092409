/* What the models that call the bounded minimum-norm distribution (cdpr_tension_distribution, the C twin
 * of cdpr/tension_distribution/minimum_norm.py) keep: its active sets, and a warm start. */
#ifndef CDPR_NATIVE_DISTRIBUTION_H
#define CDPR_NATIVE_DISTRIBUTION_H

#include "kernels.h"
#include "native.h"

#define FREE CDPR_TENSION_DISTRIBUTION_FREE
#define LOWER CDPR_TENSION_DISTRIBUTION_LOWER
#define UPPER CDPR_TENSION_DISTRIBUTION_UPPER
#define SATURATED CDPR_TENSION_DISTRIBUTION_SATURATED
#define HINTED CDPR_TENSION_DISTRIBUTION_HINTED

/* active_sets(n, rows): (free, lower, upper) with at least `rows` of the N_CABLES free, of which there are
 * 3^n less those with 0, 1 or 2 free (2^n, n 2^(n-1), n (n-1)/2 2^(n-2)) */
#define POW3(n) (((n) > 0 ? 3 : 1) * ((n) > 1 ? 3 : 1) * ((n) > 2 ? 3 : 1) * ((n) > 3 ? 3 : 1) * ((n) > 4 ? 3 : 1) \
                 * ((n) > 5 ? 3 : 1) * ((n) > 6 ? 3 : 1) * ((n) > 7 ? 3 : 1))
#define ACTIVE_SETS (POW3(N_CABLES) - N_CABLES * (1 << (N_CABLES - 1)) - (1 << N_CABLES))     /* rows = 2 */
#define ACTIVE_SETS_3 (ACTIVE_SETS - N_CABLES * (N_CABLES - 1) / 2 * (1 << (N_CABLES - 2)))     /* rows = 3 */

/* active_sets(n, rows) into sets: for each count of cables at a bound, fewest first, every combination
 * of them (itertools.combinations' order) at every product of (LOWER, UPPER) (itertools.product's order) */
static inline void active_sets(int rows, signed char (*sets)[N_CABLES])
{
    int count = 0;
    for (int bound = 0; bound <= N_CABLES - rows; bound++) {
        int chosen[N_CABLES];
        for (int i = 0; i < bound; i++)
            chosen[i] = i;
        for (;;) {
            for (int sides = 0; sides < 1 << bound; sides++) {
                for (int i = 0; i < N_CABLES; i++)
                    sets[count][i] = FREE;
                for (int i = 0; i < bound; i++)         /* the first cable's side varies slowest */
                    sets[count][chosen[i]] = sides >> (bound - 1 - i) & 1 ? UPPER : LOWER;
                count++;
            }
            int i = bound - 1;                          /* the next combination */
            while (i >= 0 && chosen[i] == N_CABLES - bound + i)
                i--;
            if (i < 0)
                break;
            chosen[i]++;
            for (int j = i + 1; j < bound; j++)
                chosen[j] = chosen[j - 1] + 1;
        }
    }
}

/* a 2-row distribution's active sets and warm start: the active set its last call returned (the hint
 * cdpr.point_mass.kernels keeps) */
typedef struct {
    signed char sets[ACTIVE_SETS][N_CABLES];
    signed char hint[N_CABLES];
    int hinted;                                  /* 0: None, the first call */
} Distribution;

static inline void distribution_start(Distribution *d)
{
    active_sets(2, d->sets);
    d->hinted = 0;
}

/* the hint a distribution's kernel takes, and what it keeps after the call (found: HINTED, the hint held) */
static inline const signed char *hint_of(const Distribution *d)
{
    return d->hinted ? d->hint : NULL;
}

static inline void keep_active_set(Distribution *d, int found, const signed char *active_set)
{
    if (!(found & HINTED))
        for (int i = 0; i < N_CABLES; i++)
            d->hint[i] = active_set[i];
    d->hinted = 1;
}

#endif
