"""The joint references of a point-mass reference motion and the cable tensions it needs: the inverse
kinematics of rigid cables (:func:`cdpr.point_mass.geometry.joint_motion`) and ``S T = m (X'' - g)``
distributed within bounds by the bounded minimum-norm distribution of paper A's controllers
(:func:`cdpr.tension_distribution.minimum_norm.tension_distribution`). Their C twin is in ``kernels.c``
(the circle's); :mod:`cdpr.point_mass` exports the one that runs.
"""
import math
from collections.abc import Sequence

from cdpr.point_mass.geometry import joint_motion, structure_matrix, virtual_force
from cdpr.point_mass.model import PointMassModel
from cdpr.tension_distribution.minimum_norm import tension_distribution
from cdpr.trajectory import circle_reference


def joint_references(reference: Sequence[float], model: PointMassModel, lower: Sequence[float],
                     upper: Sequence[float], hint: tuple[int, ...] | None = None
                     ) -> tuple[list[float], list[float], list[float], list[float], bool, tuple[int, ...]]:
    """Joint references of a point-mass reference motion and the cable tensions it needs.

    The tensions solve ``S T = m (X'' - g)`` within bounds by the bounded minimum-norm distribution of
    paper A's controllers (:func:`cdpr.tension_distribution.minimum_norm.tension_distribution`): the end-effector's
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
        :func:`cdpr.point_mass.geometry.joint_motion` at the reference (rad, rad/s, rad/s²).
    tensions : list of float
        N, within the bounds.
    saturated : bool
        True when no tensions within the bounds give that force (``tensions`` then the nearest).
    active_set : tuple
        To pass back as ``hint``.

    Raises
    ------
    cdpr.point_mass.errors.DomainError
        As :func:`cdpr.point_mass.geometry.structure_matrix`, at the reference position.
    """
    x, y, vx, vy, ax, ay = reference
    structure = ux, uy, _ = structure_matrix(x, y, model.anchors_x, model.anchors_y)
    alpha, rates, accelerations = joint_motion(structure, vx, vy, ax, ay, model.drum_radius)
    gx, gy = model.gravity
    tensions, saturated, active_set = tension_distribution((ux, uy), (model.mass * (ax - gx), model.mass * (ay - gy)),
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
