"""A planar rigid body on 4 to 8 cables, over the pulleys of passive carriages or from fixed anchors (paper
B's robot and any rigid_body robot file):

- :mod:`cdpr.rigid_body.geometry`: cable lengths, their Jacobian and Hessians, the structure matrices;
- :mod:`cdpr.rigid_body.model`: the model's parameters and its dynamics, rigid and elastic cables;
- :mod:`cdpr.rigid_body.statics`: the static equilibrium (the trajectory generator's and the plant's start);
- :mod:`cdpr.rigid_body.split`: the model split at the carriages for co-simulation, whose C twin is
  ``kernels.c`` (:mod:`cdpr.rigid_body.kernels`, :mod:`cdpr.rigid_body.layout`);
- :mod:`cdpr.rigid_body.control`: the computed-torque law on it;
- :mod:`cdpr.rigid_body.errors`: its errors.

The package exports the split plant's per-step functions that run, decided here once: the kernels where
the kernel library is loaded (:func:`cdpr.native.library`), the plain-float code otherwise
(``CDPR_NATIVE=0`` forces it).
"""
from cdpr.rigid_body import kernels, split

cable_state = kernels.cable_state or split.cable_state
force_rates = kernels.force_rates or split.force_rates
plant_step = kernels.plant_step or split.plant_step
