/* The entry points of the cdpr kernels (the C sources fmus/native/build.py lists in KERNEL_SOURCES),
 * which have no headers of their own: the build force-includes this file into each kernel source, so
 * that the compiler checks these prototypes against the definitions. */
#ifndef CDPR_KERNELS_H
#define CDPR_KERNELS_H

#define DOMAIN_ERROR (-1)

/* the point mass (point_mass.c): a model is (m, r, A_x[n], A_y[n], J[n], C[n], g_x, g_y) */
int cdpr_point_mass_step(int n, const double *model, const double *inputs, double *next);
int cdpr_point_mass_cables(int n, const double *model, const double *inputs, double *outputs);
int cdpr_point_mass_torques(int n, const double *model, const double *inputs, int n_sets, const signed char *sets,
                            const signed char *hint, double *outputs, signed char *active_set);
int cdpr_point_mass_joint_references(int n, const double *model, const double *inputs, int n_sets,
                                     const signed char *sets, const signed char *hint, double *outputs,
                                     signed char *active_set);
void cdpr_circle_reference(double t, const double *circle, double *outputs);
int cdpr_point_mass_circle_references(int n, const double *model, const double *inputs, int n_sets,
                                      const signed char *sets, const signed char *hint, double *outputs,
                                      signed char *active_set);

/* the rigid body split from its carriages (carriage.c): a plant is the flat array it describes */
int cdpr_cable_state(const double *plant, const double *inputs, double *detail);
void cdpr_force_rates(const double *plant, const double *detail, const double *inputs, double *rates);
int cdpr_plant_step(const double *plant, const double *inputs, const double *detail, double *out);

/* paper B's trajectory references (trajectory.c) */
int cdpr_reference(const double *plan, double t, double *out);
int cdpr_accelerations(const double *plan, double t, double *out);

#endif
