"""The cables of a planar rigid body (paper B's robot and any rigid_body robot file), over the pulleys of
passive carriages or from fixed anchors: lengths ``L_i(q)``, their Jacobian ``J_L = dL/dq`` and Hessians,
the structure matrices, the motor angles, for ``q = (x, y, delta, x_c1, ...)`` (the end-effector pose,
then the carriage positions; :mod:`cdpr.rigid_body.model`).

Cable geometry (eq. 2-7)
------------------------
Distal anchor ``B_i = p + R(delta) b_i``; pulley centre ``c_i = (x_c + v_ix, y_guide + v_iy)``. The
cable runs along the guide from the winch ``A_i`` towards the pulley, in the direction
``s_i = sign(c_ix - A_ix)``, tangent to the pulley on its side ``n_i = sign(A_iy - c_iy)`` (the side
away from the end-effector: below the lower pulleys, above the upper ones). It touches the pulley at
the point straight above or below ``c_i``, so ``L_i1 = |A_ix - c_ix|``. It then wraps around the pulley,
turning towards the end-effector, and leaves along the tangent through ``B_i``. With ``d = B_i - c_i``,
``D = |d|``:

- tangent length ``L_i2 = sqrt(D^2 - r_p^2)`` (right triangle: centre, tangent point, ``B_i``);
- the leaving direction makes the angle ``psi = asin(r_p / D) = acos(L_i2 / D)`` with ``d``, on the
  far side from the centre;
- ``d`` makes the angle ``theta = atan2(-n_i d_y, s_i d_x)`` with the incoming direction ``(s_i, 0)``,
  measured in the sense the cable turns;
- the cable direction turns by the wrap angle ``beta_i = theta + psi`` and ``L_p = beta_i r_p``.

Where ``B_i`` is on the end-effector side of the pulley centre (``-n_i d_y >= 0``), ``theta =
acos(s_i d_x / D)``, so ``beta_i = acos(L_i2 / D) + acos(sign(c_ix - A_ix) d_x / D)``: the printed
eq. (7) with its second term read as ``acos(sign(c_ix - A_ix) d_x / BC_i)``.

Differentiating, ``dL_i/dB_i = u_i = (L_i2 d + r_p s_i n_i (d_y, -d_x)) / D^2``, a unit vector: the
direction of the straight segment from the tangent point to ``B_i`` (sliding the tangent point round
the pulley changes the wrap and the tangent by equal and opposite amounts). Hence the Jacobian row
``[u_x, u_y, (R b_i) x u_i, ..., s_i - u_x (own carriage), ...]``, and, because ``u_i`` turns at the
rate of the transverse motion of ``B_i`` over ``L_i2``, the Hessian in ``d`` is
``u_perp u_perp^T / L_i2``. A fixed anchor is the same formulae with ``r_p = 0`` and no carriage.

On plain floats: it runs at every integrator stage. Its C twin (the split plant's cables) is in
``kernels.c``.
"""
import math
from collections.abc import Sequence
from typing import Protocol

from cdpr.rigid_body.errors import DomainError
from cdpr.rigid_body.layout import ON_PULLEY


class CableRouting(Protocol):
    """What the cable geometry reads of a :class:`cdpr.rigid_body.model.RigidBodyModel` (which imports this
    module), per cable but the radii; the model's docstring says what each is."""

    @property
    def coordinate(self) -> Sequence[int]: ...
    @property
    def pulley_x(self) -> Sequence[float]: ...
    @property
    def pulley_y(self) -> Sequence[float]: ...
    @property
    def winch_x(self) -> Sequence[float]: ...
    @property
    def run_direction(self) -> Sequence[float]: ...
    @property
    def run_side(self) -> Sequence[float]: ...
    @property
    def distal_x(self) -> Sequence[float]: ...
    @property
    def distal_y(self) -> Sequence[float]: ...
    @property
    def pulley_radius(self) -> float: ...
    @property
    def drum_radius(self) -> float: ...


# per cable (L, u_x, u_y, rb_x, rb_y, L_2): length, unit vector, rotated distal anchor, tangent length (m)
CableGeometry = tuple[float, float, float, float, float, float]
JacobianEntries = list[tuple[int, float]]    # the non-zero (coordinate, dL_i/dq) of a Jacobian row


def cable_geometry(q: Sequence[float], model: CableRouting) -> list[CableGeometry]:
    """Length and leaving direction of every cable at ``q``.

    Parameters
    ----------
    q : sequence of float
        Generalized coordinates ``(x, y, delta, x_c...)`` (m, m, rad, m).
    model : RigidBodyModel

    Returns
    -------
    list of tuple
        Per cable ``(L, u_x, u_y, rb_x, rb_y, L_2)``: the length ``L_i1 + beta_i r_p + L_i2`` (m), the
        unit vector ``u_i = dL_i/dB_i`` of the straight segment towards ``B_i``, the rotated distal anchor
        ``R(delta) b_i`` (m) and the tangent length ``L_i2`` (m).

    Raises
    ------
    DomainError
        If a distal anchor is inside a pulley, or on the winch side of the run (the cable would leave
        the pulley): the geometry of eq. (6) does not hold there.
    """
    x, y, delta = q[0], q[1], q[2]
    cos, sin = math.cos(delta), math.sin(delta)
    radius = model.pulley_radius
    geometry = []
    for k, px, py, wx, sd, side, bx0, by0 in zip(
            model.coordinate, model.pulley_x, model.pulley_y, model.winch_x,
            model.run_direction, model.run_side, model.distal_x, model.distal_y):
        rbx = cos * bx0 - sin * by0
        rby = sin * bx0 + cos * by0
        cx = px + q[k] if k >= 0 else px
        dx = x + rbx - cx
        dy = y + rby - py
        d2 = dx * dx + dy * dy
        tangent2 = d2 - radius * radius
        if not tangent2 > ON_PULLEY:
            raise DomainError(f"distal anchor ({x + rbx:.6g}, {y + rby:.6g}) m is on the pulley "
                              f"or anchor at ({cx:.6g}, {py:.6g}) m")
        tangent = math.sqrt(tangent2)
        wrap = math.asin(radius / math.sqrt(d2)) + math.atan2(-side * dy, sd * dx)
        if radius > 0.0 and wrap < 0.0:
            raise DomainError(f"distal anchor ({x + rbx:.6g}, {y + rby:.6g}) m is behind the run of "
                              f"its cable onto the pulley at ({cx:.6g}, {py:.6g}) m")
        turn = radius * sd * side
        geometry.append((sd * (cx - wx) + radius * wrap + tangent,
                         (tangent * dx + turn * dy) / d2, (tangent * dy - turn * dx) / d2, rbx, rby, tangent))
    return geometry


def cable_lengths(q: Sequence[float], model: CableRouting) -> list[float]:
    """Cable lengths ``L(q)`` (m), eq. (5)-(7)."""
    return [g[0] for g in cable_geometry(q, model)]


def jacobian_entries(g: CableGeometry, k: int, run_direction: float) -> JacobianEntries:
    """Non-zero entries ``(coordinate, dL_i/dq)`` of one cable's Jacobian row, from its geometry tuple."""
    _, ux, uy, rbx, rby, _ = g
    entries = [(0, ux), (1, uy), (2, rbx * uy - rby * ux)]
    if k >= 0:
        entries.append((k, run_direction - ux))
    return entries


def length_jacobian(q: Sequence[float], model: CableRouting) -> list[list[float]]:
    """Jacobian ``J_L = dL/dq`` (list of n rows of ``len(q)`` floats; m/m, m/rad)."""
    rows = []
    for g, k, sd in zip(cable_geometry(q, model), model.coordinate, model.run_direction):
        row = [0.0] * len(q)
        for p, a in jacobian_entries(g, k, sd):
            row[p] = a
        rows.append(row)
    return rows


def structure_matrices(q: Sequence[float], model: CableRouting
                       ) -> tuple[list[list[float]], list[list[float]]]:
    """The structure matrices ``A_e^T`` (3 x n, eq. 12) and ``A_c`` (carriages x n, eq. 15).

    The rows of ``-J_L^T``: the end-effector wrench and the carriage forces along the guides are
    ``A_e^T T`` and ``A_c T`` for cable tensions ``T``. Columns of ``A_e^T`` are ``(-u_i, -(R b_i) x u_i)``,
    ``-u_i`` pointing from the distal anchor towards the pulley; entries of ``A_c`` are
    ``u_ix - s_i``. Returned as lists of rows.
    """
    rows = length_jacobian(q, model)
    transposed = [[-row[p] for row in rows] for p in range(len(q))]
    return transposed[:3], transposed[3:]


def length_hessians(q: Sequence[float], model: CableRouting) -> list[list[list[float]]]:
    """Second derivatives ``d^2 L_i / dq^2`` (list of n symmetric ``len(q) x len(q)`` lists of rows).

    ``H_i = G_i^T K_i G_i - (u_i . R b_i) e_delta e_delta^T`` with ``G_i = d(B_i - c_i)/dq`` and
    ``K_i = u_perp u_perp^T / L_i2``. For the geometric stiffness and the statics' Jacobian.
    """
    n_q = len(q)
    hessians = []
    for (_, ux, uy, rbx, rby, tangent), k in zip(cable_geometry(q, model), model.coordinate):
        # G^T u_perp with u_perp = (-u_y, u_x): the transverse motion of B_i - c_i per coordinate
        transverse = [-uy, ux, ux * rbx + uy * rby] + [0.0] * (n_q - 3)
        if k >= 0:
            transverse[k] = uy
        hessian = [[a * b / tangent for b in transverse] for a in transverse]
        hessian[2][2] -= ux * rbx + uy * rby
        hessians.append(hessian)
    return hessians


def joint_angles(q: Sequence[float], lengths0: Sequence[float], model: CableRouting) -> list[float]:
    """Motor angles ``alpha = (L0 - L(q)) / r`` (rad, positive winding in) for reference lengths ``L0`` (m).

    The printed eq. (8) has ``(L - L0) / r_w`` (positive paying out); we keep winding in positive, as
    the torque in ``J alpha'' + b alpha' = tau - r T``.
    """
    r = model.drum_radius
    return [(l0 - length) / r for l0, length in zip(lengths0, cable_lengths(q, model))]


def cable_motion(q: Sequence[float], qd: Sequence[float], model: CableRouting
                 ) -> list[tuple[JacobianEntries, float, float]]:
    """Per cable the Jacobian row, the length rate and the convective term of the length acceleration.

    Parameters
    ----------
    q, qd : sequence of float
        Generalized coordinates ``(x, y, delta, x_c...)`` (m, m, rad, m) and their rates (m/s, rad/s).
    model : RigidBodyModel

    Returns
    -------
    list of tuple
        Per cable ``(entries, rate, convective)``: the non-zero entries ``(coordinate, dL_i/dq)`` of its
        row of ``J_L``, ``L_i' = J_L q'`` (m/s) and ``q'^T H_i q' = J_L' q'`` (m/s^2, ``H_i`` as
        :func:`length_hessians`), so that ``L_i'' = J_L q'' + q'^T H_i q'``.
    """
    omega = qd[2]
    motion = []
    for g, k, sd in zip(cable_geometry(q, model), model.coordinate, model.run_direction):
        entries = jacobian_entries(g, k, sd)
        _, ux, uy, rbx, rby, tangent = g
        rate = 0.0
        for p, a in entries:
            rate += a * qd[p]
        # the transverse speed of B_i - c_i turns u_i; the rotation of b_i adds its centripetal term
        vx = qd[0] - omega * rby - (qd[k] if k >= 0 else 0.0)
        vy = qd[1] + omega * rbx
        transverse = ux * vy - uy * vx
        motion.append((entries, rate, transverse * transverse / tangent - (ux * rbx + uy * rby) * omega * omega))
    return motion
