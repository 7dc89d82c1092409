"""Static equilibrium of paper B's robot (Sections 2.3 and 4.2): the wrench-feasibility test of a pose
and the carriage positions that go with it, on which the trajectory generator rests.

At an end-effector pose ``Q_e`` the tensions ``T`` and the carriage positions ``x_c`` must satisfy

    W - J_L(q)^T T = 0,    q = (Q_e, x_c),

whose end-effector rows are eq. (1)/(10) at rest and whose carriage rows are eq. (14) at rest. With
four cables and two carriages that is 5 equations in 6 unknowns; fixing ``T_1 = T_o*`` (Section 4.2 b)
leaves ``T_2, T_3, T_4, x_lc, x_uc``, which Levenberg-Marquardt finds (the carriages enter
non-linearly). Without carriages (the conventional scheme) the 3 equations are linear in
``T_2, T_3, T_4``. The joint references then follow from :func:`cdpr.carriage.joint_angles`.
"""
from collections import namedtuple

import numpy as np
from scipy.optimize import least_squares

from cdpr.carriage import length_hessians, length_jacobian
from cdpr.errors import CDPRError
from cdpr.point_mass import DomainError

Equilibrium = namedtuple("Equilibrium", "q tensions residual")
Equilibrium.__doc__ = """A static equilibrium: ``q`` (pose and carriage positions; m, m, rad, m...), cable
``tensions`` (N, ``tensions[0]`` the fixed one) and the 2-norm of the force/moment ``residual``
(N and N m)."""


class StaticsError(CDPRError, ValueError):
    """No feasible static equilibrium at a pose; the message names the pose and the reason."""


def _pose_text(pose):
    return f"pose (x, y, delta) = ({pose[0]:.6g} m, {pose[1]:.6g} m, {pose[2]:.6g} rad)"


def _net_force(q, tensions, model):
    """``W - J_L^T T`` (N, N m): what the cables and gravity leave unbalanced, per coordinate."""
    return np.asarray(model.gravity) - np.asarray(length_jacobian(q, model)).T @ np.asarray(tensions)


def static_equilibrium(pose, model, tension_fixed, guess=None):
    """Tensions and carriage positions that hold the end-effector at rest at ``pose``, with ``T_1`` fixed.

    Parameters
    ----------
    pose : sequence of 3 float
        End-effector pose ``(x, y, delta)`` (m, m, rad).
    model : cdpr.carriage.CarriageModel
        Four cables, with or without carriages.
    tension_fixed : float
        ``T_1 = T_o*`` (N).
    guess : Equilibrium, optional
        A nearby solution (the previous sample of a trajectory) to start from; by default the
        carriages start under the end-effector and every tension at ``tension_fixed``.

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
    if n != 4:
        raise ValueError(f"{n} cables: the statics with T_1 fixed is a square system for 4 cables only")
    scale = np.linalg.norm(model.gravity) + model.tension_max
    try:
        if n_q == 3:
            tensions = [tension_fixed, *_conventional_tensions(pose, model, tension_fixed)]
            q = pose
        else:
            q, tensions = _carriage_equilibrium(pose, model, tension_fixed, guess)
    except DomainError as exc:
        raise StaticsError(f"{_pose_text(pose)}: the solver left the model's domain ({exc})") from None
    except np.linalg.LinAlgError:
        raise StaticsError(f"{_pose_text(pose)}: the cables are singular there and cannot balance the "
                           f"end-effector") from None
    residual = float(np.linalg.norm(_net_force(q, tensions, model)))
    if not residual <= 1e-9 * scale:
        raise StaticsError(f"{_pose_text(pose)}: no static equilibrium found (the solver stopped "
                           f"with a force residual of {residual:.3g} N)")
    _check_limits(pose, q, tensions, model)
    return Equilibrium(tuple(float(v) for v in q), tensions, residual)


def _conventional_tensions(pose, model, tension_fixed):
    """``T_2, T_3, T_4`` from the 3 linear end-effector equations ``J_L^T T = W`` with ``T_1`` given."""
    transposed = np.asarray(length_jacobian(pose, model)).T
    rhs = np.asarray(model.gravity) - transposed[:, 0] * tension_fixed
    return [float(t) for t in np.linalg.solve(transposed[:, 1:], rhs)]


def _carriage_equilibrium(pose, model, tension_fixed, guess):
    """Levenberg-Marquardt on ``z = (T_2..T_4, x_c...)``; the Jacobian is analytic."""
    n_q = len(model.mass)

    def unpack(z):
        return pose + list(z[3:]), np.concatenate(([tension_fixed], z[:3]))

    def residual(z):
        q, tensions = unpack(z)
        return _net_force(q, tensions, model)

    def jacobian(z):
        q, tensions = unpack(z)
        rows = np.asarray(length_jacobian(q, model))
        carriage_columns = np.tensordot(tensions, np.asarray(length_hessians(q, model))[:, :, 3:], axes=1)
        return -np.hstack((rows[1:].T, carriage_columns))

    if guess is None:
        carriages = [min(max(pose[0], lo), hi) for lo, hi in model.travel]
        z0 = np.array([tension_fixed] * 3 + carriages)
    else:
        z0 = np.array(list(guess.tensions[1:]) + list(guess.q[3:n_q]))
    result = least_squares(residual, z0, jac=jacobian, method="lm", x_scale="jac",
                           xtol=1e-15, ftol=1e-15, gtol=1e-15)
    q, tensions = unpack(result.x)
    return q, [float(t) for t in tensions]


def _check_limits(pose, q, tensions, model):
    low, high = model.tension_min, model.tension_max
    tolerance = 1e-9 * high
    problems = [f"T_{i + 1} = {t:.6g} N is outside [{low:.6g}, {high:.6g}] N"
                for i, t in enumerate(tensions) if not low - tolerance <= t <= high + tolerance]
    problems += [f"carriage {k + 1} at x = {x:.6g} m is outside its travel [{lo:.6g}, {hi:.6g}] m"
                 for k, (x, (lo, hi)) in enumerate(zip(q[3:], model.travel)) if not lo <= x <= hi]
    if problems:
        raise StaticsError(f"{_pose_text(pose)} is not statically feasible: {'; '.join(problems)}")
