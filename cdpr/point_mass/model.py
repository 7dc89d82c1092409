"""Paper A's robot: a point mass in the plane driven by cables from fixed anchors through winches.

With ``q = X = (x, y)`` the cable lengths are ``L_i = |A_i - X|``, their Jacobian ``J_L = -S^T`` where
``S = [u_1 ... u_n]`` is the structure matrix of unit vectors ``u_i = (A_i - X)/L_i``
(:mod:`cdpr.point_mass.geometry`). The motor angles of rigid cables are ``alpha_i = -L_i / r`` (positive
winding in), so ``alpha_i' = u_i . X' / r``. Eliminating the tensions of rigid cables between the mass
``m X'' = S T + m g`` and the winches ``J alpha'' + C alpha' = tau - r T`` gives paper A's eq. (1)-(4),
with the weight added (paper A's plane is horizontal, ``g = 0``)::

    M_eq X'' + N = F_V,   M_eq = r m I + S J S^T / r,   N = S (J dS^T/dt + C S^T) X' / r - r m g,
    F_V = S tau

Everything here runs once per integrator stage, so it is written on plain floats: numpy on 2x4
arrays costs an order of magnitude more in call overhead than the arithmetic. Its C twin is
``kernels.c`` beside it; :mod:`cdpr.point_mass` exports the one that runs.
"""
from collections.abc import Sequence
from typing import NamedTuple

from cdpr.integrators import rk4_step
from cdpr.point_mass.geometry import joint_motion, structure_matrix, virtual_force
from cdpr.robot import PointMassRobot


class PointMassModel(NamedTuple):
    """Parameters of the point-mass robot: mass (kg), drum radius r (m), anchor
    coordinates (m), winch inertias J_i (kg m^2) and viscous damping C_i (N m s), one per cable, and the
    gravity ``(g_x, g_y)`` (m/s^2)."""

    mass: float
    drum_radius: float
    anchors_x: Sequence[float]
    anchors_y: Sequence[float]
    inertia: Sequence[float]
    damping: Sequence[float]
    gravity: Sequence[float]


def point_mass_model(robot: PointMassRobot) -> PointMassModel:
    """Build the :class:`PointMassModel` of a point-mass robot from :func:`cdpr.robot.load_robot`."""
    anchors = robot.cables.anchors
    return PointMassModel(
        robot.end_effector.mass, robot.winches.drum_radius,
        tuple(a[0] for a in anchors), tuple(a[1] for a in anchors),
        robot.winches.inertia, robot.winches.damping, robot.gravity)


def mass_matrix_and_drift(x: float, y: float, vx: float, vy: float, model: PointMassModel) -> tuple[
        tuple[float, float, float], tuple[float, float], tuple[list[float], list[float], list[float]]]:
    """Equivalent mass matrix ``M_eq`` and drift vector ``N`` of eq. (2) at state ``(X, X')``.

    Parameters
    ----------
    x, y : float
        Position (m).
    vx, vy : float
        Velocity (m/s).
    model : PointMassModel

    Returns
    -------
    (m11, m12, m22) : tuple of float
        The symmetric 2x2 matrix ``M_eq = r m I + S J S^T / r`` (kg m).
    (n1, n2) : tuple of float
        ``N = S (J dS^T/dt + C S^T) X' / r - r m g`` (N m, like ``F_V = S tau``).
    structure : (ux, uy, lengths)
        As :func:`cdpr.point_mass.geometry.structure_matrix` returns them, for the caller's ``F_V = S tau``.
    """
    m, r, anchors_x, anchors_y, inertia, damping, (gx, gy) = model
    structure = ux, uy, lengths = structure_matrix(x, y, anchors_x, anchors_y)
    m11 = m22 = r * m
    m12 = n1 = n2 = 0.0
    for uxi, uyi, length, j, c in zip(ux, uy, lengths, inertia, damping):
        jr = j / r
        m11 += jr * uxi * uxi
        m12 += jr * uxi * uyi
        m22 += jr * uyi * uyi
        along = uxi * vx + uyi * vy                      # u_i . X' = r alpha_i'
        # du_i/dt . X' with du_i/dt = -(I - u_i u_i^T) X' / L_i
        turning = -(vx * vx + vy * vy - along * along) / length
        coefficient = (j * turning + c * along) / r
        n1 += uxi * coefficient
        n2 += uyi * coefficient
    # the weight last and subtracted: a zero weight (+0.0) leaves every bit of N, its sign of zero too
    return (m11, m12, m22), (n1 - r * m * gx, n2 - r * m * gy), structure


def solve2(matrix: tuple[float, float, float], b1: float, b2: float) -> tuple[float, float]:
    """Solve the symmetric 2x2 system ``[[m11, m12], [m12, m22]] z = b``; returns ``(z1, z2)``."""
    m11, m12, m22 = matrix
    det = m11 * m22 - m12 * m12
    return (m22 * b1 - m12 * b2) / det, (m11 * b2 - m12 * b1) / det


def acceleration(x: float, y: float, vx: float, vy: float, tau: Sequence[float],
                 model: PointMassModel) -> tuple[float, float]:
    """End-effector acceleration ``X'' = M_eq^-1 (S tau - N)`` (m/s²) for motor torques ``tau`` (N m)."""
    matrix, (n1, n2), (ux, uy, _) = mass_matrix_and_drift(x, y, vx, vy, model)
    f1, f2 = virtual_force(ux, uy, tau)
    return solve2(matrix, f1 - n1, f2 - n2)


def derivative(state: Sequence[float], tau: Sequence[float],
               model: PointMassModel) -> tuple[float, float, float, float]:
    """State derivative of ``(x, y, vx, vy)`` under constant torques ``tau``, for :func:`cdpr.integrators.rk4_step`."""
    x, y, vx, vy = state
    ax, ay = acceleration(x, y, vx, vy, tau, model)
    return (vx, vy, ax, ay)


def step_state(state: Sequence[float], tau: Sequence[float], h: float, model: PointMassModel) -> tuple[float, ...]:
    """The state ``(x, y, vx, vy)`` after one RK4 step (:func:`cdpr.integrators.rk4_step`) of ``h``
    (s) under the torques ``tau`` (N m) held. Raises :class:`cdpr.point_mass.errors.DomainError` where a
    stage leaves the domain; a step ending on a value that is not finite is the caller's to refuse."""
    return rk4_step(derivative, state, h, tau, model)


def cable_tensions(x: float, y: float, vx: float, vy: float, tau: Sequence[float],
                   model: PointMassModel) -> list[float]:
    """Cable tensions ``T = (tau - J alpha'' - C alpha') / r`` (N) of the rigid-cable model.

    A negative value means the model needed the cable to push: a real cable would go slack.
    """
    r, inertia, damping = model.drum_radius, model.inertia, model.damping
    matrix, (n1, n2), (ux, uy, lengths) = mass_matrix_and_drift(x, y, vx, vy, model)
    f1, f2 = virtual_force(ux, uy, tau)
    ax, ay = solve2(matrix, f1 - n1, f2 - n2)
    tensions = []
    for uxi, uyi, length, j, c, t in zip(ux, uy, lengths, inertia, damping, tau):
        along = uxi * vx + uyi * vy
        turning = -(vx * vx + vy * vy - along * along) / length
        alpha_rate = along / r
        alpha_acc = (uxi * ax + uyi * ay + turning) / r
        tensions.append((t - j * alpha_acc - c * alpha_rate) / r)
    return tensions


def cable_kinematics(x: float, y: float, vx: float, vy: float, model: PointMassModel
                     ) -> tuple[list[float], list[float], list[float]]:
    """Cable lengths and the motor encoders of rigid cables at the state ``(X, X')``.

    Returns
    -------
    lengths : list of float
        ``L_i`` (m), as :func:`cdpr.point_mass.geometry.structure_matrix` gives them.
    alpha, alpha_dot : list of float
        The first two lists of :func:`cdpr.point_mass.geometry.joint_motion` (rad, rad/s).

    Raises
    ------
    cdpr.point_mass.errors.DomainError
        As :func:`cdpr.point_mass.geometry.structure_matrix`.
    """
    structure = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    alpha, rates, _ = joint_motion(structure, vx, vy, 0.0, 0.0, model.drum_radius)
    return structure[2], alpha, rates


def cable_outputs(x: float, y: float, vx: float, vy: float, tau: Sequence[float], model: PointMassModel
                  ) -> tuple[float, ...]:
    """What the point-mass plant's cables read at the state ``(X, X')`` under the torques ``tau`` (N m),
    in one call (one kernel call per step): ``(T_1 .. T_n, L_1 .. L_n, alpha_1 .. alpha_n, alpha_dot_1 ..
    alpha_dot_n)``, :func:`cable_tensions` (N) and :func:`cable_kinematics` (m, rad, rad/s) in one
    tuple, as the plant declares those outputs."""
    lengths, alpha, alpha_dot = cable_kinematics(x, y, vx, vy, model)
    return (*cable_tensions(x, y, vx, vy, tau, model), *lengths, *alpha, *alpha_dot)

def motor_angles(x: float, y: float, vx: float, vy: float, model: PointMassModel
                 ) -> tuple[list[float], list[float]]:
    """Motor angles and rates of rigid cables at the state ``(X, X')`` (rad, rad/s): what the encoders of
    the point-mass plant read, :func:`cable_kinematics` less the lengths."""
    return cable_kinematics(x, y, vx, vy, model)[1:]
