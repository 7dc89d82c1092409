"""Paper B's trajectory generator (Section 4.2): :mod:`cdpr.trajectory_generation.plan` plans the references
through waypoints (the statics solved at initialization, interpolated by
:mod:`cdpr.trajectory_generation.cubic_spline`) and samples them; ``kernels.c`` is the C twin of the
sampling, :mod:`cdpr.trajectory_generation.kernels` its binding, :mod:`cdpr.trajectory_generation.layout`
what they share.

The package exports the sampling that runs, decided here once: the kernel where the kernel library is
loaded (:func:`cdpr.native.library`), the plain-float function otherwise (``CDPR_NATIVE=0`` forces it).
"""
from cdpr.trajectory_generation import kernels, plan

reference = kernels.reference or plan.reference
accelerations = kernels.accelerations or plan.accelerations
