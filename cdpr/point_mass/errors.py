"""The errors of the point-mass model."""
from cdpr.errors import CDPRError


class DomainError(CDPRError, ArithmeticError):
    """The state left the point-mass model's domain (the mass reached an anchor, or a value is not finite)."""
