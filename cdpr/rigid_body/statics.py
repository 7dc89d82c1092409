"""Static equilibrium of paper B's robot (Sections 2.3 and 4.2): the wrench-feasibility test of a pose
and the carriage positions that go with it, on which the trajectory generator rests.

At an end-effector pose ``Q_e`` the tensions ``T`` and the carriage positions ``x_c`` must satisfy

    W - J_L(q)^T T = 0,    q = (Q_e, x_c),

whose end-effector rows are eq. (1)/(10) at rest and whose carriage rows are eq. (14) at rest. With
four cables and two carriages that is 5 equations in 6 unknowns; fixing ``T_1 = T_o*`` (Section 4.2 b)
leaves ``T_2, T_3, T_4`` and the carriage positions ``x_c``, which Newton's method finds (the carriages
enter non-linearly). Without carriages (the conventional scheme) the 3 equations are linear in
``T_2, T_3, T_4``. The joint references then follow from :func:`cdpr.rigid_body.geometry.joint_angles`.

More than four cables leave more than one tension free (redundancy ``n - 3``): the statics take the
tensions nearest ``T_o*`` on every cable (:func:`rest_tensions`, the minimum-norm distribution about
``T_o*``). With carriages the carriage positions are free as well: :func:`static_equilibrium` holds them
where the caller says, and refuses to place them (a distribution that also places the carriages is
not implemented).

On plain floats: the trajectory generator solves these inside the FMUs, which carry only the standard
library. ``tests/test_float_statics.py`` checks the solutions against scipy's Levenberg-Marquardt.
"""
import math
from collections.abc import Collection, Sequence
from typing import NamedTuple

from cdpr.errors import SingularMatrixError
from cdpr.linear_algebra import least_norm, solve
from cdpr.rigid_body.errors import DomainError, StaticsError
from cdpr.rigid_body.geometry import length_hessians, length_jacobian
from cdpr.rigid_body.model import RigidBodyModel

# Newton steps: the shipped trajectories' solves take 1-10 (the last finding no decrease)
MAX_ITERATIONS = 50
# smallest fraction of a Newton step tried before the residual is taken as converged (or stuck)
MIN_STEP_FRACTION = 2.0 ** -10

class Equilibrium(NamedTuple):
    """A static equilibrium: ``q`` (pose and carriage positions; m, m, rad, m...), cable
    ``tensions`` (N, ``tensions[0]`` the fixed one) and the 2-norm of the force/moment ``residual``
    (N and N m)."""

    q: tuple[float, ...]
    tensions: list[float]
    residual: float


def _pose_text(pose: Sequence[float]) -> str:
    return f"pose (x, y, delta) = ({pose[0]:.6g} m, {pose[1]:.6g} m, {pose[2]:.6g} rad)"


def net_force(q: Sequence[float], tensions: Collection[float], model: RigidBodyModel) -> list[float]:
    """``W - J_L^T T`` (N, N m): what the cables and gravity leave unbalanced, per coordinate."""
    rows = length_jacobian(q, model)
    return [w - sum(row[p] * t for row, t in zip(rows, tensions)) for p, w in enumerate(model.gravity)]


def static_equilibrium(pose: Sequence[float], model: RigidBodyModel, tension_fixed: float,
                       guess: Equilibrium | None = None, carriages: Sequence[float] | None = None) -> Equilibrium:
    """Tensions and carriage positions that hold the end-effector at rest at ``pose``, with ``T_1`` fixed.

    Parameters
    ----------
    pose : sequence of 3 float
        End-effector pose ``(x, y, delta)`` (m, m, rad).
    model : cdpr.rigid_body.model.RigidBodyModel
        Four cables or more, with or without carriages.
    tension_fixed : float
        ``T_1 = T_o*`` (N); on more than four cables, the tension every cable is held nearest to
        (:func:`rest_tensions`).
    guess : Equilibrium, optional
        A nearby solution (the previous sample of a trajectory) to start from; by default the
        carriages start under the end-effector and every tension at ``tension_fixed``.
    carriages : sequence of float, optional
        On more than four cables over carriages, where the carriages are held (m), which the statics
        do not fix there: without it that equilibrium is refused (ValueError). Not read otherwise.

    Returns
    -------
    Equilibrium
        With ``residual`` below 1e-9 of the forces involved.

    Raises
    ------
    StaticsError
        When the solver does not converge, a tension falls outside ``[tension_min, tension_max]``,
        or a carriage outside its travel; the message names the pose and every violation.
    """
    pose = [float(v) for v in pose]
    n_q, n = len(model.mass), len(model.inertia)
    if n > 4 and n_q > 3 and carriages is None:
        raise ValueError(f"{n} cables over {n_q - 3} carriages: the statics leave the carriage positions free "
                         f"besides {n - 3} tensions; they are solved for 4 cables over carriages (T_1 = T_o*), for "
                         f"more from fixed anchors, and with the carriages held where given: a tension "
                         f"distribution that also places the carriages is not implemented")
    scale = math.hypot(*model.gravity) + model.tension_max
    try:
        if n > 4:
            q = pose + [float(x) for x in (carriages or ())]
            tensions = rest_tensions(q, model, tension_fixed)
        elif n_q == 3:
            tensions = [tension_fixed, *_conventional_tensions(pose, model, tension_fixed)]
            q = pose
        else:
            q, tensions = _carriage_equilibrium(pose, model, tension_fixed, guess)
    except DomainError as exc:
        raise StaticsError(f"{_pose_text(pose)}: the solver left the model's domain ({exc})") from None
    except SingularMatrixError:
        raise StaticsError(f"{_pose_text(pose)}: the cables are singular there and cannot balance the "
                           f"end-effector") from None
    residual = math.hypot(*net_force(q, tensions, model))
    if not residual <= 1e-9 * scale:
        raise StaticsError(f"{_pose_text(pose)}: no static equilibrium found (the solver stopped "
                           f"with a force residual of {residual:.3g} N)")
    _check_limits(pose, q, tensions, model)
    return Equilibrium(tuple(float(v) for v in q), tensions, residual)


def rest_tensions(q: Sequence[float], model: RigidBodyModel, tension_offset: float) -> list[float]:
    """The tensions nearest ``tension_offset`` on every cable that hold every coordinate of ``q`` at rest.

    ``T = T_o 1 + (J_L^T)^+ (W - J_L^T T_o 1)``: the minimum-norm solution of the statics ``J_L^T T = W``
    (every coordinate's row, the carriages' too) about ``T_o``, bounds not imposed; at any rank
    (:func:`cdpr.linear_algebra.least_norm`: with carriages ``J_L^T`` loses rank at symmetric poses).
    Where no tensions balance ``q``, the least-squares ones: the caller checks the residual.

    Parameters
    ----------
    q : sequence of float
        Pose and carriage positions (m, m, rad, m...).
    model : cdpr.rigid_body.model.RigidBodyModel
        At least as many cables as coordinates.
    tension_offset : float
        ``T_o`` (N).

    Returns
    -------
    list of float
        Tensions (N), one per cable.
    """
    rows = length_jacobian(q, model)
    residual = net_force(q, [tension_offset] * len(rows), model)
    change, _, _ = least_norm([[row[p] for row in rows] for p in range(len(q))], residual)
    return [tension_offset + c for c in change]


def _conventional_tensions(pose: Sequence[float], model: RigidBodyModel, tension_fixed: float) -> list[float]:
    """``T_2, T_3, T_4`` from the 3 linear end-effector equations ``J_L^T T = W`` with ``T_1`` given."""
    rows = length_jacobian(pose, model)
    return solve([[row[p] for row in rows[1:]] for p in range(3)],
                 [w - rows[0][p] * tension_fixed for p, w in enumerate(model.gravity)])


def _carriage_equilibrium(pose: list[float], model: RigidBodyModel, tension_fixed: float, guess: Equilibrium | None
                          ) -> tuple[list[float], list[float]]:
    """Newton's method with backtracking on ``z = (T_2..T_4, x_c...)``; the Jacobian is analytic.

    A step is halved until it lowers the residual norm, and the iteration ends when no fraction down
    to :data:`MIN_STEP_FRACTION` does: the residual is then at its rounding floor, or the solver
    stuck (which the caller's residual check reports).
    """
    n_q = len(model.mass)

    def unpack(z: Sequence[float]) -> tuple[list[float], list[float]]:
        return pose + list(z[3:]), [tension_fixed, *z[:3]]

    def residual(z: Sequence[float]) -> list[float] | None:
        try:
            return net_force(*unpack(z), model)
        except DomainError:
            return None

    def jacobian(z: Sequence[float]) -> list[list[float]]:
        q, tensions = unpack(z)
        rows = length_jacobian(q, model)
        hessians = length_hessians(q, model)
        return [[-row[p] for row in rows[1:]]
                + [-sum(t * h[p][c] for t, h in zip(tensions, hessians)) for c in range(3, n_q)]
                for p in range(n_q)]

    if guess is None:
        z = [tension_fixed] * 3 + [min(max(pose[0], lo), hi) for lo, hi in model.travel]
    else:
        z = list(guess.tensions[1:]) + list(guess.q[3:n_q])
    force = residual(z)
    if force is None:
        raise DomainError(f"the start {z} is outside the geometric domain")
    norm = math.hypot(*force)
    for _ in range(MAX_ITERATIONS):
        step = solve(jacobian(z), [-f for f in force])
        fraction = 1.0
        while fraction >= MIN_STEP_FRACTION:
            trial = [a + fraction * b for a, b in zip(z, step)]
            trial_force = residual(trial)
            trial_norm = math.inf if trial_force is None else math.hypot(*trial_force)
            if trial_force is not None and trial_norm < norm:
                z, force, norm = trial, trial_force, trial_norm
                break
            fraction *= 0.5
        else:
            break
    return unpack(z)


def _check_limits(pose: Sequence[float], q: Sequence[float], tensions: Sequence[float], model: RigidBodyModel) -> None:
    low, high = model.tension_min, model.tension_max
    tolerance = 1e-9 * high
    problems = [f"T_{i + 1} = {t:.6g} N is outside [{low:.6g}, {high:.6g}] N"
                for i, t in enumerate(tensions) if not low - tolerance <= t <= high + tolerance]
    problems += [f"carriage {k + 1} at x = {x:.6g} m is outside its travel [{lo:.6g}, {hi:.6g}] m"
                 for k, (x, (lo, hi)) in enumerate(zip(q[3:], model.travel)) if not lo <= x <= hi]
    if problems:
        raise StaticsError(f"{_pose_text(pose)} is not statically feasible: {'; '.join(problems)}")
