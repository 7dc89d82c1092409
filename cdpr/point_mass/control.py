"""Paper A's computed-torque law on the point mass (eq. 34-36; NCGPC is the same law with its own gains,
:func:`cdpr.control.ncgpc_gains`): the virtual force ``F_V = M_eq(X) [K_P e + K_D e' + X_r''] + N(X, X')``
with ``e = X_r - X`` and ``N`` the drift of :func:`cdpr.point_mass.model.mass_matrix_and_drift`, which holds
the nominal model's weight (``- r m g``, zero on paper A's horizontal plane), distributed over the motor
torques within bounds. Its C twin is in ``kernels.c``; :mod:`cdpr.point_mass` exports the one that runs.
"""
from collections.abc import Sequence

from cdpr.point_mass.model import PointMassModel, mass_matrix_and_drift
from cdpr.tension_distribution.minimum_norm import tension_distribution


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
    model : cdpr.point_mass.model.PointMassModel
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
    within bounds by :func:`cdpr.tension_distribution.minimum_norm.tension_distribution`.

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
    tau, saturated, active_set = tension_distribution((ux, uy), (f1, f2), lower, upper, hint)
    return (f1, f2), tau, saturated, active_set
