"""Paper A's control laws, NCGPC (eq. 26-33) and computed-torque control (eq. 34-36): the gains.

Both ask for the acceleration ``a = X_r'' + K_D e' + K_P e`` (``e = X_r - X``) of their nominal model;
NCGPC takes its gains from the prediction horizon (eq. 28), CTC from the user. With ``K_P = 10/(3T^2)``
and ``K_D = 10/(4T)`` the two are the same controller. The laws themselves are each model's:
:func:`cdpr.point_mass.control.distributed_torques` (the force distributed over the motor torques) and
:func:`cdpr.rigid_body.control.rigid_body_torques` (the wrench over the cable tensions, plus the
winches' own dynamics).
"""
import math
from collections.abc import Sequence

RELATIVE_DEGREE = 2  # of the point mass with torque inputs: position, then acceleration


def ncgpc_gains(horizon: float, rho: int) -> list[float]:
    """NCGPC gains of eq. (28): ``K_j = rho! (2 rho + 1) / (T^(rho - j) j! (rho + j + 1))``.

    Parameters
    ----------
    horizon : float
        Prediction horizon ``T`` (s), > 0.
    rho : int
        Relative degree, 1 to 4 (the Taylor expansion of the predicted error stops at ``rho``).

    Returns
    -------
    list of float
        ``[K_0, ..., K_rho]`` (units s^(j - rho)); ``K_rho = 1``.
    """
    if not (isinstance(rho, int) and 1 <= rho <= 4):
        raise ValueError(f"rho = {rho!r}: NCGPC gains are defined for integer relative degree 1 to 4")
    if not horizon > 0.0:
        raise ValueError(f"horizon = {horizon!r} s must be > 0")
    return [math.factorial(rho) * (2 * rho + 1)
            / (horizon ** (rho - j) * math.factorial(j) * (rho + j + 1)) for j in range(rho + 1)]


def error_dynamics_poles(gains: Sequence[float]) -> list[complex]:
    """Roots of ``s^rho + K_(rho-1) s^(rho-1) + ... + K_0`` (1/s): the closed-loop error poles (eq. 33)."""
    import numpy  # analysis only, not in the control loop

    return [complex(p) for p in numpy.roots(list(reversed(gains)))]
