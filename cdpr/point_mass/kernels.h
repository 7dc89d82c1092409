/* The point-mass kernels (kernels.c): their declarations; the constants and array layouts they use are
 * layout.h's. */
#ifndef CDPR_POINT_MASS_KERNELS_H
#define CDPR_POINT_MASS_KERNELS_H

#include "layout.h"

/* step_state(): `next` (the state after one RK4 step) of `inputs` (STEP_INPUTS). Returns 0 (or DOMAIN_ERROR,
 * as every kernel here where the plain-float code raises). */
int cdpr_point_mass_step(int n, const double *model, const double *inputs, double *next);

/* cable_outputs(): `outputs` (CABLE_OUTPUTS) at `inputs` (CABLE_INPUTS). Returns 0. */
int cdpr_point_mass_cables(int n, const double *model, const double *inputs, double *outputs);

/* distributed_torques(): `outputs` (TORQUE_OUTPUTS) at `inputs` (TORQUE_INPUTS), the torques distributed by
 * cdpr_tension_distribution() over the `n_sets` active `sets`, from `hint` (or NULL); returns its result,
 * the active set in `active_set` unless it is the hint. */
int cdpr_point_mass_torques(int n, const double *model, const double *inputs, int n_sets, const signed char *sets,
                            const signed char *hint, double *outputs, signed char *active_set);

/* circle_reference() of cdpr/trajectory.py: `reference` (x, y, vx, vy, ax, ay) of paper A's `circle` (CIRCLE_INPUTS'
 * circle: R, a'', c_x, c_y, a_0) at time t. */
void cdpr_point_mass_circle(double t, const double *circle, double *reference);

/* circle_references(): `outputs` (CIRCLE_OUTPUTS) at `inputs` (CIRCLE_INPUTS); returns as
 * cdpr_point_mass_torques(). */
int cdpr_point_mass_circle_references(int n, const double *model, const double *inputs, int n_sets,
                                      const signed char *sets, const signed char *hint, double *outputs,
                                      signed char *active_set);

/* joint_references(): `outputs` (CIRCLE_OUTPUTS, the reference copied into them) at `inputs` (JOINT_INPUTS);
 * returns as cdpr_point_mass_torques(). */
int cdpr_point_mass_joint_references(int n, const double *model, const double *inputs, int n_sets,
                                     const signed char *sets, const signed char *hint, double *outputs,
                                     signed char *active_set);

#endif
