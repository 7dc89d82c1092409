"""Paper A's robot, and any point-mass robot file: a point mass on 3 to 8 cables from fixed anchors.

- :mod:`cdpr.point_mass.geometry`: cable lengths, the structure matrix, the motor angles of rigid cables;
- :mod:`cdpr.point_mass.model`: the model's parameters and its dynamics (paper A's eq. 1-4);
- :mod:`cdpr.point_mass.references`: a reference motion's joint references and the tensions it needs;
- :mod:`cdpr.point_mass.control`: the computed-torque law on it;
- ``kernels.c``: the C twin of their per-step functions (:mod:`cdpr.point_mass.kernels`,
  :mod:`cdpr.point_mass.layout`);
- :mod:`cdpr.point_mass.errors`: its errors.

The package exports the per-step functions that run, decided here once: the kernels where the kernel
library is loaded (:func:`cdpr.native.library`), the plain-float code otherwise (``CDPR_NATIVE=0``
forces it).
"""
from cdpr.point_mass import control, kernels, model, references

step_state = kernels.step_state or model.step_state
cable_outputs = kernels.cable_outputs or model.cable_outputs
distributed_torques = kernels.distributed_torques or control.distributed_torques
circle_references = kernels.circle_references or references.circle_references
