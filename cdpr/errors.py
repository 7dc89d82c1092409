"""The one base of every error the physics core raises, so that a caller catches ``cdpr``'s errors as one,
and the errors of ``cdpr``'s own modules (each package has its own errors module:
:mod:`cdpr.point_mass.errors`, :mod:`cdpr.rigid_body.errors`, :mod:`cdpr.trajectory_generation.errors`)."""


class CDPRError(Exception):
    """A robot description, pose, trajectory or model state that the physics cannot use; the message
    says which and why."""


class RobotError(CDPRError, ValueError):
    """A robot description is incomplete or unphysical; the message names the file and field
    (:mod:`cdpr.robot`)."""


class SingularMatrixError(CDPRError, ArithmeticError):
    """A linear system without a unique solution (a zero pivot after partial pivoting;
    :mod:`cdpr.linear_algebra`)."""
