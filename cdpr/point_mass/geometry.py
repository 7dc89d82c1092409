"""The cables of a point mass at ``X = (x, y)`` from fixed anchors ``A_i``: lengths ``L_i = |A_i - X|``, the
structure matrix ``S = [u_1 ... u_n]`` of unit vectors ``u_i = (A_i - X)/L_i`` (``J_L = -S^T``), and the
motor angles of rigid cables ``alpha_i = -L_i / r`` (positive winding in) with their rates and
accelerations. On plain floats: it runs at every integrator stage.
"""
import math
from collections.abc import Sequence

from cdpr.point_mass.errors import DomainError
from cdpr.point_mass.layout import ON_ANCHOR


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
        If the end-effector lies on an anchor (within :data:`cdpr.point_mass.layout.ON_ANCHOR`), where
        the direction of that cable is undefined, or its position is not finite.
    """
    if not (math.isfinite(x) and math.isfinite(y)):
        raise DomainError(f"end-effector position ({x}, {y}) m is not finite")
    ux, uy, lengths = [], [], []
    for ax, ay in zip(anchors_x, anchors_y):
        dx, dy = ax - x, ay - y
        length = math.sqrt(dx * dx + dy * dy)
        if not length > ON_ANCHOR:
            raise DomainError(f"end-effector at ({x:.6g}, {y:.6g}) m is on anchor ({ax:.6g}, {ay:.6g}) m")
        ux.append(dx / length)
        uy.append(dy / length)
        lengths.append(length)
    return ux, uy, lengths


def virtual_force(ux: Sequence[float], uy: Sequence[float], tau: Sequence[float]) -> tuple[float, float]:
    """``F_V = S tau`` (N m) for structure matrix columns ``(ux, uy)`` and torques ``tau`` (N m)."""
    f1 = f2 = 0.0
    for uxi, uyi, t in zip(ux, uy, tau):
        f1 += uxi * t
        f2 += uyi * t
    return f1, f2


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
