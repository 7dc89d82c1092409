"""The pythonfmu components: one small file per FMU in ``plant/``, ``controllers/`` and ``trajectory/``,
all FMI plumbing in :mod:`fmus.base` (the component contract), the helpers components share at this
level (:mod:`fmus.point_mass_robot`, :mod:`fmus.rigid_body_robot`, :mod:`fmus.computed_torque`) and
their errors in :mod:`fmus.errors`."""
