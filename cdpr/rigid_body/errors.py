"""The errors of the rigid-body model and its statics."""
from cdpr.errors import CDPRError


class DomainError(CDPRError, ArithmeticError):
    """The state left the rigid-body model's domain (a distal anchor on its pulley or anchor, or behind the
    run of its cable; a cable wound in whole; a mass matrix that is not positive definite)."""


class StaticsError(CDPRError, ValueError):
    """No feasible static equilibrium at a pose; the message names the pose and the reason."""
