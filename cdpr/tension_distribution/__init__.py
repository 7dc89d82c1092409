"""Tension distribution: the cable tensions (or motor torques) that give a wrench within bounds, ``A t = w``,
``t_min <= t <= t_max``.

- :mod:`cdpr.tension_distribution.minimum_norm`: the bounded minimum-norm distribution on plain floats,
  the one every caller of that algorithm uses (paper A's controllers and trajectories, the rigid body's
  ``"qp"``), with its C twin ``minimum_norm.c`` (:mod:`cdpr.tension_distribution.kernels`) and what
  they share (:mod:`cdpr.tension_distribution.layout`);
- :mod:`cdpr.tension_distribution.solvers`: the four methods by name on plain floats (Pott's closed forms,
  the bounded minimum norm, a feasibility LP), for the rigid-body controllers inside the FMUs;
- :mod:`cdpr.tension_distribution.analysis`: the same four methods on numpy and scipy for the analyses
  (workspace, stiffness), with the reason when they find no tensions.

It imports no robot model: a structure matrix and bounds in, tensions out.
"""
