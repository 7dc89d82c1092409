/* Generated from layout.py beside this file by `python -m cdpr.native.layout`: edit that, not this.
 *
 * Kernels of the point-mass robot (cdpr/point_mass/kernels.c) for n cables: the RK4 step, the
 * cables' outputs, the computed-torque force distributed within bounds, paper A's circle, the joint
 * references of a reference motion (the circle's or any other). Every array is laid out as below; a kernel
 * returns DOMAIN_ERROR where the plain-float code raises, else what it says.
 */
#ifndef CDPR_POINT_MASS_H
#define CDPR_POINT_MASS_H

#define CDPR_POINT_MASS_ON_ANCHOR 1e-09
#define CDPR_POINT_MASS_DOMAIN_ERROR (-1)

/* model: mass, drum_radius, anchors_x[n], anchors_y[n], inertia[n], damping[n], gravity[2] */
#define CDPR_POINT_MASS_MODEL_MASS 0
#define CDPR_POINT_MASS_MODEL_DRUM_RADIUS 1
#define CDPR_POINT_MASS_MODEL_ANCHORS_X 2
#define CDPR_POINT_MASS_MODEL_ANCHORS_Y(n) (2 + (n))
#define CDPR_POINT_MASS_MODEL_INERTIA(n) (2 + 2 * (n))
#define CDPR_POINT_MASS_MODEL_DAMPING(n) (2 + 3 * (n))
#define CDPR_POINT_MASS_MODEL_GRAVITY(n) (2 + 4 * (n))
#define CDPR_POINT_MASS_MODEL_SIZE(n) (4 + 4 * (n))

/* step_inputs: state[4], tau[n], h */
#define CDPR_POINT_MASS_STEP_INPUTS_STATE 0
#define CDPR_POINT_MASS_STEP_INPUTS_TAU 4
#define CDPR_POINT_MASS_STEP_INPUTS_H(n) (4 + (n))
#define CDPR_POINT_MASS_STEP_INPUTS_SIZE(n) (5 + (n))

/* cable_inputs: state[4], tau[n] */
#define CDPR_POINT_MASS_CABLE_INPUTS_STATE 0
#define CDPR_POINT_MASS_CABLE_INPUTS_TAU 4
#define CDPR_POINT_MASS_CABLE_INPUTS_SIZE(n) (4 + (n))

/* cable_outputs: tensions[n], lengths[n], alpha[n], alpha_dot[n] */
#define CDPR_POINT_MASS_CABLE_OUTPUTS_TENSIONS 0
#define CDPR_POINT_MASS_CABLE_OUTPUTS_LENGTHS(n) (n)
#define CDPR_POINT_MASS_CABLE_OUTPUTS_ALPHA(n) (2 * (n))
#define CDPR_POINT_MASS_CABLE_OUTPUTS_ALPHA_DOT(n) (3 * (n))
#define CDPR_POINT_MASS_CABLE_OUTPUTS_SIZE(n) (4 * (n))

/* torque_inputs: state[4], reference[6], kp[2], kd[2], lower[n], upper[n] */
#define CDPR_POINT_MASS_TORQUE_INPUTS_STATE 0
#define CDPR_POINT_MASS_TORQUE_INPUTS_REFERENCE 4
#define CDPR_POINT_MASS_TORQUE_INPUTS_KP 10
#define CDPR_POINT_MASS_TORQUE_INPUTS_KD 12
#define CDPR_POINT_MASS_TORQUE_INPUTS_LOWER 14
#define CDPR_POINT_MASS_TORQUE_INPUTS_UPPER(n) (14 + (n))
#define CDPR_POINT_MASS_TORQUE_INPUTS_SIZE(n) (14 + 2 * (n))

/* torque_outputs: force[2], tau[n] */
#define CDPR_POINT_MASS_TORQUE_OUTPUTS_FORCE 0
#define CDPR_POINT_MASS_TORQUE_OUTPUTS_TAU 2
#define CDPR_POINT_MASS_TORQUE_OUTPUTS_SIZE(n) (2 + (n))

/* circle_inputs: t, circle[5], lower[n], upper[n] */
#define CDPR_POINT_MASS_CIRCLE_INPUTS_T 0
#define CDPR_POINT_MASS_CIRCLE_INPUTS_CIRCLE 1
#define CDPR_POINT_MASS_CIRCLE_INPUTS_LOWER 6
#define CDPR_POINT_MASS_CIRCLE_INPUTS_UPPER(n) (6 + (n))
#define CDPR_POINT_MASS_CIRCLE_INPUTS_SIZE(n) (6 + 2 * (n))

/* circle_outputs: reference[6], alpha[n], alpha_dot[n], alpha_ddot[n], tensions[n] */
#define CDPR_POINT_MASS_CIRCLE_OUTPUTS_REFERENCE 0
#define CDPR_POINT_MASS_CIRCLE_OUTPUTS_ALPHA 6
#define CDPR_POINT_MASS_CIRCLE_OUTPUTS_ALPHA_DOT(n) (6 + (n))
#define CDPR_POINT_MASS_CIRCLE_OUTPUTS_ALPHA_DDOT(n) (6 + 2 * (n))
#define CDPR_POINT_MASS_CIRCLE_OUTPUTS_TENSIONS(n) (6 + 3 * (n))
#define CDPR_POINT_MASS_CIRCLE_OUTPUTS_SIZE(n) (6 + 4 * (n))

/* joint_inputs: reference[6], lower[n], upper[n] */
#define CDPR_POINT_MASS_JOINT_INPUTS_REFERENCE 0
#define CDPR_POINT_MASS_JOINT_INPUTS_LOWER 6
#define CDPR_POINT_MASS_JOINT_INPUTS_UPPER(n) (6 + (n))
#define CDPR_POINT_MASS_JOINT_INPUTS_SIZE(n) (6 + 2 * (n))

#endif
