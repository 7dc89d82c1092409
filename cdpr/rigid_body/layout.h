/* Generated from layout.py beside this file by `python -m cdpr.native.layout`: edit that, not this.
 *
 * Kernels of the split plant (cdpr/rigid_body/kernels.c, the plant half of cdpr/rigid_body/split.py):
 * the cable state at a communication point, the rates of the carriage forces, the RK4 step. For n cables
 * and n_c carriages; every array is laid out as below, a kernel returns DOMAIN_ERROR where the plain-float
 * code raises, else 0.
 */
#ifndef CDPR_SPLIT_H
#define CDPR_SPLIT_H

#define CDPR_SPLIT_ON_PULLEY 1e-18
#define CDPR_SPLIT_DOMAIN_ERROR 1

/* cable: carriage, pulley_x, pulley_y, winch_x, run_direction, run_side, distal_x, distal_y, unstretched0,
 * inertia, motor_damping */
#define CDPR_SPLIT_CABLE_CARRIAGE 0
#define CDPR_SPLIT_CABLE_PULLEY_X 1
#define CDPR_SPLIT_CABLE_PULLEY_Y 2
#define CDPR_SPLIT_CABLE_WINCH_X 3
#define CDPR_SPLIT_CABLE_RUN_DIRECTION 4
#define CDPR_SPLIT_CABLE_RUN_SIDE 5
#define CDPR_SPLIT_CABLE_DISTAL_X 6
#define CDPR_SPLIT_CABLE_DISTAL_Y 7
#define CDPR_SPLIT_CABLE_UNSTRETCHED0 8
#define CDPR_SPLIT_CABLE_INERTIA 9
#define CDPR_SPLIT_CABLE_MOTOR_DAMPING 10
#define CDPR_SPLIT_CABLE_SIZE 11

/* plant: n, n_c, mass, inertia, gravity_x, gravity_y, pulley_radius, drum_radius, axial_stiffness,
 * axial_damping, cables[11 n] */
#define CDPR_SPLIT_PLANT_N 0
#define CDPR_SPLIT_PLANT_N_C 1
#define CDPR_SPLIT_PLANT_MASS 2
#define CDPR_SPLIT_PLANT_INERTIA 3
#define CDPR_SPLIT_PLANT_GRAVITY_X 4
#define CDPR_SPLIT_PLANT_GRAVITY_Y 5
#define CDPR_SPLIT_PLANT_PULLEY_RADIUS 6
#define CDPR_SPLIT_PLANT_DRUM_RADIUS 7
#define CDPR_SPLIT_PLANT_AXIAL_STIFFNESS 8
#define CDPR_SPLIT_PLANT_AXIAL_DAMPING 9
#define CDPR_SPLIT_PLANT_CABLES 10
#define CDPR_SPLIT_PLANT_SIZE(n) (10 + 11 * (n))

/* detail: tension, ux, uy, arm, carriage, run_direction, transverse, tangent, along, stretch, unstretched,
 * stretch_rate, length */
#define CDPR_SPLIT_DETAIL_TENSION 0
#define CDPR_SPLIT_DETAIL_UX 1
#define CDPR_SPLIT_DETAIL_UY 2
#define CDPR_SPLIT_DETAIL_ARM 3
#define CDPR_SPLIT_DETAIL_CARRIAGE 4
#define CDPR_SPLIT_DETAIL_RUN_DIRECTION 5
#define CDPR_SPLIT_DETAIL_TRANSVERSE 6
#define CDPR_SPLIT_DETAIL_TANGENT 7
#define CDPR_SPLIT_DETAIL_ALONG 8
#define CDPR_SPLIT_DETAIL_STRETCH 9
#define CDPR_SPLIT_DETAIL_UNSTRETCHED 10
#define CDPR_SPLIT_DETAIL_STRETCH_RATE 11
#define CDPR_SPLIT_DETAIL_LENGTH 12
#define CDPR_SPLIT_DETAIL_SIZE 13

/* cable_state: accelerations[3], forces[n_c], cables[13 n] */
#define CDPR_SPLIT_CABLE_STATE_ACCELERATIONS 0
#define CDPR_SPLIT_CABLE_STATE_FORCES 3
#define CDPR_SPLIT_CABLE_STATE_CABLES(n_c) (3 + (n_c))
#define CDPR_SPLIT_CABLE_STATE_SIZE(n_c, n) (3 + (n_c) + 13 * (n))

/* state: pose[3], rates[3], alpha[n], alpha_dot[n] */
#define CDPR_SPLIT_STATE_POSE 0
#define CDPR_SPLIT_STATE_RATES 3
#define CDPR_SPLIT_STATE_ALPHA 6
#define CDPR_SPLIT_STATE_ALPHA_DOT(n) (6 + (n))
#define CDPR_SPLIT_STATE_SIZE(n) (6 + 2 * (n))

/* carriages: x_c[n_c], v_c[n_c], a_c[n_c] */
#define CDPR_SPLIT_CARRIAGES_X_C 0
#define CDPR_SPLIT_CARRIAGES_V_C(n_c) (n_c)
#define CDPR_SPLIT_CARRIAGES_A_C(n_c) (2 * (n_c))
#define CDPR_SPLIT_CARRIAGES_SIZE(n_c) (3 * (n_c))

/* cable_state_inputs: lag, state[6 + 2 n], carriages[3 n_c] */
#define CDPR_SPLIT_CABLE_STATE_INPUTS_LAG 0
#define CDPR_SPLIT_CABLE_STATE_INPUTS_STATE 1
#define CDPR_SPLIT_CABLE_STATE_INPUTS_CARRIAGES(n) (7 + 2 * (n))
#define CDPR_SPLIT_CABLE_STATE_INPUTS_SIZE(n, n_c) (7 + 2 * (n) + 3 * (n_c))

/* force_rate_inputs: state[6 + 2 n], tau[n], carriages[3 n_c] */
#define CDPR_SPLIT_FORCE_RATE_INPUTS_STATE 0
#define CDPR_SPLIT_FORCE_RATE_INPUTS_TAU(n) (6 + 2 * (n))
#define CDPR_SPLIT_FORCE_RATE_INPUTS_CARRIAGES(n) (6 + 3 * (n))
#define CDPR_SPLIT_FORCE_RATE_INPUTS_SIZE(n, n_c) (6 + 3 * (n) + 3 * (n_c))

/* step_inputs: h, lag, state[6 + 2 n], tau[n], carriages[3 n_c] */
#define CDPR_SPLIT_STEP_INPUTS_H 0
#define CDPR_SPLIT_STEP_INPUTS_LAG 1
#define CDPR_SPLIT_STEP_INPUTS_STATE 2
#define CDPR_SPLIT_STEP_INPUTS_TAU(n) (8 + 2 * (n))
#define CDPR_SPLIT_STEP_INPUTS_CARRIAGES(n) (8 + 3 * (n))
#define CDPR_SPLIT_STEP_INPUTS_SIZE(n, n_c) (8 + 3 * (n) + 3 * (n_c))

#endif
