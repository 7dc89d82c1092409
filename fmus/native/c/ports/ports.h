/* Ports of the plain-float Python the kernels do not cover, operation for operation and in the order of
 * its sums, so that they round alike: each function names the Python function it ports. The Python stays
 * the specification; where it raises, the port returns PORT_DOMAIN (cdpr.point_mass.errors.DomainError) or
 * PORT_SINGULAR (cdpr.errors.SingularMatrixError) with the same message in the instance's
 * reason, or REFUSED for any other error.
 *
 * Python's sum() of floats (3.11) starts from the integer 0 and adds left to right: a C sum from 0.0
 * rounds alike. math.hypot is CPython 3.11's vector_norm (python_hypot). */
#ifndef CDPR_NATIVE_PORTS_H
#define CDPR_NATIVE_PORTS_H

#include "kernels.h"
#include "native.h"

#define PORT_DOMAIN (-2)
#define PORT_SINGULAR (-3)
#define PORT_STATICS (-4)                                     /* cdpr.rigid_body.errors.StaticsError */
#define SPLIT(name) CDPR_SPLIT_##name                          /* cdpr/rigid_body/layout.h's */
#define PLANT_SIZE SPLIT(PLANT_SIZE)(N_CABLES)

#define N_Q (3 + N_CARRIAGES)                                /* generalized coordinates (x, y, delta, x_c...) */
#define CARRIAGE_SLOTS (N_CARRIAGES > 0 ? N_CARRIAGES : 1)    /* C has no empty arrays */
#define GEOMETRY_FIELDS 6                                     /* L, u_x, u_y, rb_x, rb_y, L_2 */
#define MAX_ROWS (N_Q > 3 ? N_Q : 3)                          /* of the linear solves: statics (N_Q), 3 DOF */

/* cdpr.rigid_body.geometry.RigidBodyModel */
typedef struct {
    double mass[N_Q], damping[N_Q], gravity[N_Q];
    int coordinate[N_CABLES];
    double pulley_x[N_CABLES], pulley_y[N_CABLES], winch_x[N_CABLES], run_direction[N_CABLES], run_side[N_CABLES];
    double pulley_radius;
    double distal_x[N_CABLES], distal_y[N_CABLES], inertia[N_CABLES], motor_damping[N_CABLES], drum_radius;
    double tension_min, tension_max;
    double travel[CARRIAGE_SLOTS][2];
    double axial_stiffness, axial_damping;                   /* NAN for a robot of rigid cables only */
} RigidBodyModel;

/* the parameters fmus/rigid_body_robot.robot_model reads (GEOMETRY, and DYNAMICS where given: else NAN);
 * the per-carriage ones NULL without carriages */
typedef struct {
    double g_x, g_y, m_e, r_p, r_w, EA, I_e, c_a;
    const double *A_x, *A_y, *b_x, *b_y, *J, *b_m;
    const double *guide_y, *v_x, *v_y;
} RobotParameters;

/* math.hypot(*values) */
double python_hypot(int n, const double *values);
/* repr(list) of floats: "[1.0, 2.5]" */
const char *python_list_repr(const double *values, int n, char *buffer, size_t size);

/* fmus.rigid_body_robot.robot_model with cdpr.rigid_body.model.rigid_body_model: travel per carriage, tension range */
void robot_model(RigidBodyModel *model, const RobotParameters *p, const double (*travel)[2], double tension_min,
                 double tension_max);
/* cdpr.rigid_body.geometry and cdpr.rigid_body.model */
int cable_geometry(Instance *c, const double *q, const RigidBodyModel *model, double (*geometry)[GEOMETRY_FIELDS]);
int cable_lengths(Instance *c, const double *q, const RigidBodyModel *model, double *lengths);
int length_jacobian(Instance *c, const double *q, const RigidBodyModel *model, double (*rows)[N_Q]);
int length_hessians(Instance *c, const double *q, const RigidBodyModel *model, double (*hessians)[N_Q][N_Q]);
int pretensioned_joint_angles(Instance *c, const double *q, const double *tensions, const RigidBodyModel *model,
                              double *alpha);
int rigid_step(Instance *c, const double *state, const double *tau, double h, const RigidBodyModel *model,
               double *next);                              /* rk4_step(rigid_derivative, ...) */
int rigid_tensions(Instance *c, const double *state, const double *tau, const RigidBodyModel *model,
                   double *tensions);
/* cdpr.rigid_body.split.split_plant(model, zeros) as carriage.c's kernels take it */
void split_plant(const RigidBodyModel *model, double *plant);

/* cdpr.rigid_body.geometry.cable_motion(q, qd, model): per cable the non-zero entries (coordinate, dL_i/dq) of its
 * Jacobian row, L_i' and q'^T H_i q' */
typedef struct {
    int count[N_CABLES], coordinates[N_CABLES][4];
    double entries[N_CABLES][4], rates[N_CABLES], convective[N_CABLES];
} Motion;
int cable_motion(Instance *c, const double *q, const double *qd, const RigidBodyModel *model, Motion *motion);

/* cdpr.linear_algebra: matrices row after row */
int solve(Instance *c, int n, const double *matrix, const double *rhs, double *z);
int least_norm(Instance *c, int d, int m, const double *matrix, const double *rhs, double *x, double *nu);

/* cdpr.tension_distribution.solvers.solve_tensions(A, w, t_min, t_max, method) for the 3 rows of a rigid
 * body's A; qp_sets the ACTIVE_SETS_3 active sets of active_sets(n, 3) (distribution.h), for "qp" */
#define TENSION_METHODS {"closed_form", "improved_closed_form", "qp"}
int solve_tensions(Instance *c, const double (*A)[N_CABLES], const double *w, const double *t_min,
                   const double *t_max, const char *method, const signed char (*qp_sets)[N_CABLES],
                   double *tensions, int *solved);

/* cdpr.rigid_body.statics.static_equilibrium(pose, model, tension_fixed, guess, carriages): 0, or PORT_STATICS with
 * the StaticsError's message (REFUSED for another error); guess (its q and tensions) NULL for none,
 * carriages NULL but on more than four cables over carriages */
int static_equilibrium(Instance *c, const double *pose, const RigidBodyModel *model, double tension_fixed,
                       const double *guess_q, const double *guess_tensions, const double *carriages, double *q,
                       double *tensions);

/* cdpr.trajectory_generation.cubic_spline.not_a_knot_spline(x, values): n knots, m quantities, values[knot * m + quantity];
 * coefficients[(interval * m + quantity) * 4 + power], highest power first */
int not_a_knot_spline(Instance *c, int n, int m, const double *x, const double *values, double *coefficients);

#endif
