"""Paper A's robot: a point mass in the plane driven by cables from fixed anchors through winches.

With ``q = X = (x, y)`` the cable lengths are ``L_i = |A_i - X|``, their Jacobian ``J_L = -S^T`` where
``S = [u_1 ... u_n]`` is the structure matrix of unit vectors ``u_i = (A_i - X)/L_i``. The motor angles
of rigid cables are ``alpha_i = -L_i / r`` (positive winding in), so ``alpha_i' = u_i . X' / r``.
Eliminating the tensions of rigid cables between the mass ``m X'' = S T + m g`` and the winches
``J alpha'' + C alpha' = tau - r T`` gives paper A's eq. (1)-(4), with the weight added (paper A's
plane is horizontal, ``g = 0``)::

    M_eq X'' + N = F_V,   M_eq = r m I + S J S^T / r,   N = S (J dS^T/dt + C S^T) X' / r - r m g,
    F_V = S tau

Everything here runs once per integrator stage, so it is written on plain floats: numpy on 2x4
arrays costs an order of magnitude more in call overhead than the arithmetic.
"""
import math
from collections import namedtuple
from collections.abc import Sequence

from cdpr.errors import CDPRError
from cdpr.integrators import rk4_step
from cdpr.robot import Robot
from cdpr.tension_distribution import tension_distribution
from cdpr.trajectory import circle_reference

PointMassModel = namedtuple("PointMassModel", "mass drum_radius anchors_x anchors_y inertia damping gravity")
PointMassModel.__doc__ = """Parameters of the point-mass robot: mass (kg), drum radius r (m), anchor
coordinates (m), winch inertias J_i (kg m^2) and viscous damping C_i (N m s), one per cable, and the
gravity ``(g_x, g_y)`` (m/s^2)."""


class DomainError(CDPRError, ArithmeticError):
    """The state left the model's domain (the mass reached an anchor, or a value is not finite)."""


def point_mass_model(robot: Robot) -> PointMassModel:
    """Build the :class:`PointMassModel` of a robot description from :func:`cdpr.robot.load_robot`."""
    return PointMassModel(
        robot["mass"], robot["drum_radius"],
        tuple(a[0] for a in robot["anchors"]), tuple(a[1] for a in robot["anchors"]),
        tuple(robot["inertia"]), tuple(robot["damping"]), tuple(robot["gravity"]))


def structure_matrix(x: float, y: float, anchors_x: Sequence[float], anchors_y: Sequence[float]
                     ) -> tuple[list[float], list[float], list[float]]:
    """Columns of the structure matrix ``S`` and the cable lengths at position ``(x, y)``.

    Parameters
    ----------
    x, y : float
        End-effector position (m).
    anchors_x, anchors_y : sequence of float
        Anchor coordinates ``A_i`` (m).

    Returns
    -------
    ux, uy : list of float
        Unit vectors ``u_i = (A_i - X)/L_i`` from the end-effector towards each anchor.
    lengths : list of float
        Cable lengths ``L_i = |A_i - X|`` (m).

    Raises
    ------
    DomainError
        If the end-effector lies on an anchor, where the direction of that cable is undefined, or
        its position is not finite.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        raise DomainError(f"end-effector position ({x}, {y}) m is not finite")
    ux, uy, lengths = [], [], []
    for ax, ay in zip(anchors_x, anchors_y):
        dx, dy = ax - x, ay - y
        length = math.sqrt(dx * dx + dy * dy)
        if not length > 1e-9:
            raise DomainError(f"end-effector at ({x:.6g}, {y:.6g}) m is on anchor ({ax:.6g}, {ay:.6g}) m")
        ux.append(dx / length)
        uy.append(dy / length)
        lengths.append(length)
    return ux, uy, lengths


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
        As :func:`structure_matrix` returns them, for the caller's ``F_V = S tau``.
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


def virtual_force(ux: Sequence[float], uy: Sequence[float], tau: Sequence[float]) -> tuple[float, float]:
    """``F_V = S tau`` (N m) for structure matrix columns ``(ux, uy)`` and torques ``tau`` (N m)."""
    f1 = f2 = 0.0
    for uxi, uyi, t in zip(ux, uy, tau):
        f1 += uxi * t
        f2 += uyi * t
    return f1, f2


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


def step_state(state: Sequence[float], tau: Sequence[float], h: float,
               model: PointMassModel) -> tuple[float, float, float, float]:
    """The state ``(x, y, vx, vy)`` after one RK4 step (:func:`cdpr.integrators.rk4_step`) of ``h``
    (s) under the torques ``tau`` (N m) held. Raises :class:`DomainError` where a stage leaves the
    domain; a step ending on a value that is not finite is the caller's to refuse."""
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


def joint_motion(structure: tuple[Sequence[float], Sequence[float], Sequence[float]], vx: float, vy: float,
                 ax: float, ay: float, drum_radius: float) -> tuple[list[float], list[float], list[float]]:
    """Motor angles, rates and accelerations of rigid cables along a motion ``(X, X', X'')``.

    Parameters
    ----------
    structure : (ux, uy, lengths)
        :func:`structure_matrix` at the position ``X``.
    vx, vy : float
        Velocity ``X'`` (m/s).
    ax, ay : float
        Acceleration ``X''`` (m/s²).
    drum_radius : float
        ``r`` (m).

    Returns
    -------
    alpha : list of float
        ``alpha_i = -L_i / r`` (rad, positive winding in: 0 is a cable of zero length).
    alpha_dot : list of float
        ``alpha_i' = -L_i' / r = u_i . X' / r`` (rad/s).
    alpha_ddot : list of float
        ``alpha_i'' = (u_i . X'' + du_i/dt . X') / r`` (rad/s²), exact, with
        ``du_i/dt . X' = -(|X'|^2 - (u_i . X')^2) / L_i``.
    """
    alpha, rates, accelerations = [], [], []
    speed2 = vx * vx + vy * vy
    for uxi, uyi, length in zip(*structure):
        along = uxi * vx + uyi * vy
        alpha.append(-length / drum_radius)
        rates.append(along / drum_radius)
        accelerations.append((uxi * ax + uyi * ay - (speed2 - along * along) / length) / drum_radius)
    return alpha, rates, accelerations


def cable_kinematics(x: float, y: float, vx: float, vy: float, model: PointMassModel
                     ) -> tuple[list[float], list[float], list[float]]:
    """Cable lengths and the motor encoders of rigid cables at the state ``(X, X')``.

    Returns
    -------
    lengths : list of float
        ``L_i`` (m), as :func:`structure_matrix` gives them.
    alpha, alpha_dot : list of float
        The first two lists of :func:`joint_motion` (rad, rad/s).

    Raises
    ------
    DomainError
        As :func:`structure_matrix`.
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


def joint_references(reference: Sequence[float], model: PointMassModel, lower: Sequence[float],
                     upper: Sequence[float], hint: tuple[int, ...] | None = None
                     ) -> tuple[list[float], list[float], list[float], list[float], bool, tuple[int, ...]]:
    """Joint references of a point-mass reference motion and the cable tensions it needs.

    The tensions solve ``S T = m (X'' - g)`` within bounds by the bounded minimum-norm distribution of
    paper A's controllers (:func:`cdpr.tension_distribution.tension_distribution`): the end-effector's
    need, the winches' inertia and damping left out (the model's ``inertia`` and ``damping`` are not used).

    Parameters
    ----------
    reference : sequence of 6 float
        ``(x, y, vx, vy, ax, ay)`` (m, m/s, m/s²).
    model : PointMassModel
        Its mass, drum radius, anchors and gravity.
    lower, upper : sequence of float
        Tension bounds per cable (N), finite.
    hint : tuple, optional
        The active set returned by the previous call.

    Returns
    -------
    alpha, alpha_dot, alpha_ddot : list of float
        :func:`joint_motion` at the reference (rad, rad/s, rad/s²).
    tensions : list of float
        N, within the bounds.
    saturated : bool
        True when no tensions within the bounds give that force (``tensions`` then the nearest).
    active_set : tuple
        To pass back as ``hint``.

    Raises
    ------
    DomainError
        As :func:`structure_matrix`, at the reference position.
    """
    x, y, vx, vy, ax, ay = reference
    structure = ux, uy, _ = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    alpha, rates, accelerations = joint_motion(structure, vx, vy, ax, ay, model.drum_radius)
    gx, gy = model.gravity
    tensions, saturated, active_set = tension_distribution(ux, uy, model.mass * (ax - gx), model.mass * (ay - gy),
                                                           lower, upper, hint)
    return alpha, rates, accelerations, tensions, saturated, active_set


def circle_references(t: float, circle: Sequence[float], model: PointMassModel, lower: Sequence[float],
                      upper: Sequence[float], hint: tuple[int, ...] | None = None
                      ) -> tuple[tuple[float, ...], bool, tuple[int, ...]]:
    """Paper A's circle at ``t`` (s), :func:`cdpr.trajectory.circle_reference` of ``circle`` = ``(R,
    a'', c_x, c_y, a_0)``, and its :func:`joint_references`: what a circle gives a point mass, in one
    call (one kernel call per step).

    Returns
    -------
    outputs : tuple of float
        ``(x, y, vx, vy, ax, ay)`` (m, m/s, m/s²) and the joint references at them, ``alpha``,
        ``alpha_dot``, ``alpha_ddot`` and the tensions (n each, as :func:`joint_references`), in one
        tuple, as the circle trajectory declares those outputs.
    saturated, active_set
        As :func:`joint_references`.
    """
    reference = circle_reference(t, *circle)
    alpha, alpha_dot, alpha_ddot, tensions, saturated, active_set = joint_references(reference, model, lower, upper,
                                                                                     hint)
    return (*reference, *alpha, *alpha_dot, *alpha_ddot, *tensions), saturated, active_set

def force_shortfall(reference: Sequence[float], tensions: Sequence[float], model: PointMassModel) -> float:
    """``|m (X'' - g) - S T|`` (N): the part of the force a reference motion needs that the tensions
    ``T`` (N) do not give, at the reference ``(x, y, vx, vy, ax, ay)`` (m, m/s, m/s²)."""
    x, y, _, _, ax, ay = reference
    ux, uy, _ = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    f1, f2 = virtual_force(ux, uy, tensions)
    gx, gy = model.gravity
    return math.hypot(model.mass * (ax - gx) - f1, model.mass * (ay - gy) - f2)
