"""The pythonfmu components: one small file per FMU in ``plant/``, ``controllers/`` and ``trajectory/``,
all FMI plumbing in :mod:`fmus.base` (the component contract and the life cycle) and the modules it
hands its other jobs to (:mod:`fmus.declarations`, :mod:`fmus.accessors`, :mod:`fmus.fmu_state`,
:mod:`fmus.model_description`), none of which imports ``cdpr``; :mod:`fmus.robot_component`, the base
of this project's components (the robot file, the package version); the helpers components share at
this level (:mod:`fmus.point_mass_robot`, :mod:`fmus.rigid_body_robot`, :mod:`fmus.computed_torque`)
and their errors in :mod:`fmus.errors`."""
