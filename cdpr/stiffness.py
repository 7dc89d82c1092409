"""Stiffness of paper B's robots (Section 2.3, Figure 4): Pott's stiffness matrix, cable plus geometric,
the directional stiffness along x, and its map over the frame with Pott's force distribution.

With the motors locked, cable ``i`` is a spring on its unstretched length ``l_i``: ``T_i = EA (L_i - l_i)
/ l_i``, so ``dT_i/dL_i = k_i = EA / l_i``, where ``l_i = L_i / (1 + T_i / EA)`` is the length that carries
``T_i`` (as :func:`cdpr.rigid_body.model.pretensioned_joint_angles`). The cables exert ``-J_L^T T`` on the
mechanism; the stiffness is the negative of its derivative along ``q``::

    K = J_L^T diag(k) J_L + sum_i T_i d^2 L_i / dq^2

Pott's ``K = A^T k A + sum_i T_i dA_i/dq`` in our sign convention (his structure matrix ``A^T`` is
``-J_L^T``): the first term is the cable stiffness, the second the geometric stiffness, which the
tensions alone set (:func:`cdpr.rigid_body.geometry.length_hessians`).

Passive carriages are free to slide: under a slowly applied load on the end-effector they move until
they feel no net force again, so the end-effector feels the Schur complement of the carriage block
(:func:`reduced_stiffness`). The directional stiffness along a unit direction ``d`` of the
end-effector's translation is the force along ``d`` per unit displacement along ``d`` that it causes,
``1 / (d^T C d)`` with ``C`` the inverse of the end-effector's (reduced) stiffness: the stiffness index
along a direction of Moradi, ref. 44 of paper B.
"""
import math
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import root

from cdpr.rigid_body.errors import DomainError
from cdpr.rigid_body.geometry import cable_lengths, length_hessians, length_jacobian, structure_matrices
from cdpr.rigid_body.model import RigidBodyModel, rigid_body_model
from cdpr.robot import RigidBodyRobot
from cdpr.tension_distribution.analysis import solve_tensions
from cdpr.workspace import inside_frame


def cable_stiffness(lengths: Iterable[float], tensions: Iterable[float], axial_stiffness: float) -> list[float]:
    """Axial stiffness ``k_i = EA / l_i`` (N/m) of cables of lengths ``L_i`` (m) carrying ``T_i`` (N).

    ``l_i = L_i / (1 + T_i / EA)`` is the unstretched length, so ``k_i = (EA + T_i) / L_i``.
    """
    return [(axial_stiffness + t) / length for length, t in zip(lengths, tensions)]


def stiffness_matrix(jacobian: ArrayLike, hessians: ArrayLike, tensions: ArrayLike,
                     stiffness: ArrayLike) -> NDArray[np.float64]:
    """Pott's stiffness matrix ``K = J_L^T diag(k) J_L + sum_i T_i H_i`` (N/m, N, N m/rad blocks).

    Parameters
    ----------
    jacobian : array_like of shape (n, n_q)
        ``J_L = dL/dq`` (m/m, m/rad).
    hessians : array_like of shape (n, n_q, n_q)
        ``H_i = d^2 L_i / dq^2``.
    tensions : array_like of shape (n,)
        Cable tensions ``T`` (N).
    stiffness : array_like of shape (n,)
        Axial stiffness ``k_i`` of each cable (N/m), :func:`cable_stiffness`.

    Returns
    -------
    ndarray of shape (n_q, n_q)
        Symmetric; the restoring generalized force is ``-K dq`` for a small displacement ``dq``.
    """
    J = np.asarray(jacobian, dtype=float)
    return J.T @ (np.asarray(stiffness, dtype=float)[:, None] * J) + np.tensordot(
        np.asarray(tensions, dtype=float), np.asarray(hessians, dtype=float), axes=1)


def rigid_body_stiffness_matrix(q: Sequence[float], tensions: Sequence[float],
                              model: RigidBodyModel) -> NDArray[np.float64]:
    """Pott's stiffness matrix of a :class:`cdpr.rigid_body.model.RigidBodyModel` at ``q`` under ``tensions`` (N).

    Needs the elastic cable's ``axial_stiffness``; every coordinate of ``q`` (carriages too) is kept.
    """
    if model.axial_stiffness is None:
        raise ValueError("the robot description gives no elastic cable (cables.axial_stiffness), so "
                         "its cable stiffness is infinite")
    stiffness = cable_stiffness(cable_lengths(q, model), tensions, model.axial_stiffness)
    return stiffness_matrix(length_jacobian(q, model), length_hessians(q, model), tensions, stiffness)


def reduced_stiffness(matrix: ArrayLike, kept: Iterable[int]) -> NDArray[np.float64]:
    """Stiffness felt at the coordinates ``kept`` when the others move freely to stay in balance.

    The Schur complement ``K_kk - K_kf K_ff^-1 K_fk`` (``f`` the free coordinates: passive carriages).
    """
    K = np.asarray(matrix, dtype=float)
    kept = list(kept)
    free = [p for p in range(K.shape[0]) if p not in kept]
    if not free:
        return K[np.ix_(kept, kept)]
    return K[np.ix_(kept, kept)] - K[np.ix_(kept, free)] @ np.linalg.solve(K[np.ix_(free, free)],
                                                                          K[np.ix_(free, kept)])


def directional_stiffness(matrix: ArrayLike, direction: ArrayLike) -> float:
    """``1 / (d^T K^-1 d)`` (N/m): force along the unit vector ``d`` per unit displacement along ``d``.

    ``direction`` has the size of ``matrix`` (a translation direction has zeros in its rotation
    entries). Negative when ``K`` is not positive definite along ``d`` (the pose is unstable).
    """
    d = np.asarray(direction, dtype=float)
    d = d / np.linalg.norm(d)
    return float(1.0 / (d @ np.linalg.solve(np.asarray(matrix, dtype=float), d)))


def pott_equilibrium(pose: Sequence[float], model: RigidBodyModel, tension_min: float,
                     tension_max: float) -> tuple[tuple[float, ...], list[float]] | None:
    """Carriage positions and tensions at ``pose`` from Pott's closed-form force distribution.

    For fixed anchors the tensions are Pott's closed form for the end-effector's structure matrix
    (:func:`cdpr.tension_distribution.analysis.solve_tensions`, ``"closed_form"``). Passive carriages must be in
    balance too: they sit where the closed-form tensions for the structure matrix at their positions
    leave no force along their guides (a root in the carriage positions, from under the end-effector).

    Parameters
    ----------
    pose : sequence of 3 float
        ``(x, y, delta)`` (m, m, rad).
    model : cdpr.rigid_body.model.RigidBodyModel
    tension_min, tension_max : float
        The bounds (N); their middle is where the closed form starts.

    Returns
    -------
    (q, tensions) or None
        ``q`` with the carriage positions (m) and the tensions (N), or None where the closed form
        leaves the bounds, the carriages find no balance within their travel, or the pose is singular.
    """
    pose = tuple(float(v) for v in pose)
    if not model.travel:
        tensions = _closed_form(pose, model, tension_min, tension_max)
        return None if tensions is None else (pose, tensions)
    # The closed form depends on the bounds only through their middle, so during the search the
    # bounds are widened around it: the tensions stay defined wherever the carriages are tried.
    middle = 0.5 * (tension_min + tension_max)
    wide = (middle - 1e6 * tension_max, middle + 1e6 * tension_max)

    def carriage_forces(carriages):
        q = (*pose, *carriages)
        tensions = _closed_form(q, model, *wide)
        if tensions is None:
            raise DomainError(f"singular structure matrix at {q}")
        return np.asarray(structure_matrices(q, model)[1]) @ tensions

    start = [min(max(pose[0], low), high) for low, high in model.travel]
    try:
        solution = root(carriage_forces, start, method="hybr", options={"xtol": 1e-13})
    except DomainError:
        return None
    q = (*pose, *solution.x.tolist())
    if not solution.success or not all(low <= x <= high for x, (low, high) in zip(q[3:], model.travel)):
        return None
    tensions = _closed_form(q, model, tension_min, tension_max)
    return None if tensions is None else (q, tensions)


def _closed_form(q, model, tension_min, tension_max):
    """Pott's closed-form tensions (N) for the end-effector's structure matrix at ``q``, or None where
    they leave the bounds, the pose is singular or outside the model's domain."""
    try:
        found = solve_tensions(structure_matrices(q, model)[0], -np.asarray(model.gravity[:3]),
                               tension_min, tension_max, method="closed_form")
    except (DomainError, ValueError):
        return None
    return found.tensions.tolist() if found.solved else None


def x_stiffness_map(robot: RigidBodyRobot, xs: Sequence[float], ys: Sequence[float], tension_min: float,
                    tension_max: float, orientation: float = 0.0) -> list[list[float | None]]:
    """The end-effector's directional stiffness along +x (N/m) over a grid, as paper B's Figure 4.

    Parameters
    ----------
    robot : cdpr.robot.RigidBodyRobot
        From :func:`cdpr.robot.load_robot`, with elastic cables.
    xs, ys : sequence of float
        Grid of end-effector positions (m).
    tension_min, tension_max : float
        Bounds of Pott's force distribution (N).
    orientation : float
        End-effector orientation (rad).

    Returns
    -------
    list of list of float or None
        ``stiffness[j][i]`` at ``(xs[i], ys[j])``, None where the end-effector leaves the frame
        (:func:`cdpr.workspace.inside_frame`) or :func:`pott_equilibrium` finds no tensions.
        Carriages move freely (:func:`reduced_stiffness`).
    """
    model = rigid_body_model(robot)
    inside = inside_frame(robot, orientation)
    along_x = [1.0, 0.0, 0.0]
    rows = []
    for y in ys:
        row: list[float | None] = []
        for x in xs:
            found = pott_equilibrium((x, y, orientation), model, tension_min, tension_max) if inside(x, y) else None
            if found is None:
                row.append(None)
                continue
            K = reduced_stiffness(rigid_body_stiffness_matrix(*found, model), range(3))
            value = directional_stiffness(K, along_x)
            row.append(value if math.isfinite(value) else None)
        rows.append(row)
    return rows
