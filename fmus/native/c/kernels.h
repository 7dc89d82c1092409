/* The cdpr kernels the models call (the .c files of cdpr/<package>/, compiled as they are; fmus/native/build.py
 * lists them by cdpr.native.kernel_sources()), by their own headers, which include the layouts
 * (layout.h) every array they take is laid out by: each package's folder beside this file, as in an FMU's
 * sources/, whose folder is the include path. */
#ifndef CDPR_NATIVE_KERNELS_H
#define CDPR_NATIVE_KERNELS_H

#include "point_mass/kernels.h"
#include "rigid_body/kernels.h"
#include "tension_distribution/minimum_norm.h"
#include "trajectory_generation/kernels.h"

#endif
