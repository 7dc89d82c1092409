"""Paper A's control laws: NCGPC (eq. 26-33) and computed-torque control (eq. 34-36).

Both produce the virtual force ``F_V = M_eq(X) [K_P e + K_D e' + X_r''] + N(X, X')`` with
``e = X_r - X`` and ``N`` the drift of :func:`cdpr.point_mass.mass_matrix_and_drift`, which holds the
nominal model's weight (``- r m g``, zero on paper A's horizontal plane); NCGPC takes its gains
from the prediction horizon (eq. 28), CTC from the user. With ``K_P = 10/(3T^2)`` and
``K_D = 10/(4T)`` the two are the same controller.
"""
import math
from collections.abc import Sequence

from cdpr.point_mass import PointMassModel, mass_matrix_and_drift
from cdpr.tension_distribution import tension_distribution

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


def computed_torque_force(state: Sequence[float], reference: Sequence[float], kp: Sequence[float],
                          kd: Sequence[float], model: PointMassModel
                          ) -> tuple[tuple[float, float], list[float], list[float]]:
    """Virtual force of the computed-torque law ``F_V = M_eq [Kp e + Kd e' + X_r''] + N``, where
    ``N = S (J dS^T/dt + C S^T) X' / r - r m g`` compensates the nominal model's weight too.

    Parameters
    ----------
    state : sequence of 4 float
        ``(x, y, vx, vy)`` of the end-effector (m, m/s), as measured.
    reference : sequence of 6 float
        ``(x_ref, y_ref, vx_ref, vy_ref, ax_ref, ay_ref)`` (m, m/s, m/s²).
    kp, kd : sequence of 2 float
        Diagonal gains per axis (1/s², 1/s).
    model : cdpr.point_mass.PointMassModel
        The controller's own (nominal) model of the robot.

    Returns
    -------
    (f1, f2) : tuple of float
        The virtual force ``F_V`` (N m, since ``F_V = S tau``).
    ux, uy : list of float
        Structure matrix columns at the measured position, for the tension distribution.
    """
    x, y, vx, vy = state
    x_ref, y_ref, vx_ref, vy_ref, ax_ref, ay_ref = reference
    (m11, m12, m22), (n1, n2), (ux, uy, _) = mass_matrix_and_drift(x, y, vx, vy, model)
    a1 = kp[0] * (x_ref - x) + kd[0] * (vx_ref - vx) + ax_ref
    a2 = kp[1] * (y_ref - y) + kd[1] * (vy_ref - vy) + ay_ref
    return (m11 * a1 + m12 * a2 + n1, m12 * a1 + m22 * a2 + n2), ux, uy


def distributed_torques(state: Sequence[float], reference: Sequence[float], kp: Sequence[float],
                        kd: Sequence[float], model: PointMassModel, lower: Sequence[float], upper: Sequence[float],
                        hint: tuple[int, ...] | None = None
                        ) -> tuple[tuple[float, float], list[float], bool, tuple[int, ...]]:
    """Motor torques of the computed-torque law: its force :func:`computed_torque_force` distributed
    within bounds by :func:`cdpr.tension_distribution.tension_distribution`.

    Parameters
    ----------
    state, reference, kp, kd, model
        As :func:`computed_torque_force` takes them.
    lower, upper : sequence of float
        Torque bounds per motor (N m).
    hint : tuple, optional
        The active set returned by the previous call.

    Returns
    -------
    (f1, f2) : tuple of float
        The virtual force ``F_V`` (N m).
    tau : list of float
        Motor torques (N m), within the bounds; ``S tau = F_V`` unless saturated.
    saturated : bool
        True when no torques within the bounds produce ``F_V`` (``tau`` then gives the nearest).
    active_set : tuple
        To pass back as ``hint``.

    A force that is not finite (inputs beyond floats) gives torques that are not finite either: the
    caller checks ``F_V``.
    """
    (f1, f2), ux, uy = computed_torque_force(state, reference, kp, kd, model)
    tau, saturated, active_set = tension_distribution(ux, uy, f1, f2, lower, upper, hint)
    return (f1, f2), tau, saturated, active_set
