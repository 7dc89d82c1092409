/* The split plant's kernels (kernels.c): their declarations; the constants and array layouts they use are
 * layout.h's. */
#ifndef CDPR_SPLIT_KERNELS_H
#define CDPR_SPLIT_KERNELS_H

#include "layout.h"

/* cable_state(): the cable state (CABLE_STATE) of `plant` (PLANT) at `inputs` (CABLE_STATE_INPUTS). */
int cdpr_split_cable_state(const double *plant, const double *inputs, double *cable_state);

/* force_rates(): the rates of the carriage forces (n_c) from `cable_state` at `inputs` (FORCE_RATE_INPUTS). */
void cdpr_split_force_rates(const double *plant, const double *cable_state, const double *inputs, double *rates);

/* plant_step(): `out` (STATE) one RK4 step after `inputs` (STEP_INPUTS), from `cable_state` (cdpr_split_cable_state()'s
 * at the step's start, or NULL). */
int cdpr_split_plant_step(const double *plant, const double *inputs, const double *cable_state, double *out);

#endif
