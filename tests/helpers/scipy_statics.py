"""The statics and splines of paper B's trajectory generator as they were computed with numpy and scipy
(Levenberg-Marquardt, ``CubicSpline``) before :mod:`cdpr.rigid_body.statics` and
:mod:`cdpr.trajectory_generation.cubic_spline` moved
to plain floats: the independent reference of ``tests/test_float_statics.py``."""
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import least_squares

from cdpr.rigid_body.geometry import length_hessians, length_jacobian
from cdpr.rigid_body.model import pretensioned_joint_angles


def net_force(q, tensions, model):
    """``W - J_L^T T`` (N, N m) with numpy."""
    return np.asarray(model.gravity) - np.asarray(length_jacobian(q, model)).T @ np.asarray(tensions)


def equilibrium(pose, model, tension_fixed, guess=None):
    """``(q, tensions)`` at ``pose`` with ``T_1`` fixed: Levenberg-Marquardt on ``(T_2..T_4, x_c...)``
    from ``guess`` (a previous ``(q, tensions)``), by default the carriages under the end-effector;
    for fixed anchors the linear solve. No limits checked."""
    pose = [float(v) for v in pose]
    if len(model.mass) == 3:
        transposed = np.asarray(length_jacobian(pose, model)).T
        rhs = np.asarray(model.gravity) - transposed[:, 0] * tension_fixed
        return pose, [tension_fixed, *(float(t) for t in np.linalg.solve(transposed[:, 1:], rhs))]

    def unpack(z):
        return pose + list(z[3:]), np.concatenate(([tension_fixed], z[:3]))

    def jacobian(z):
        q, tensions = unpack(z)
        rows = np.asarray(length_jacobian(q, model))
        carriage_columns = np.tensordot(tensions, np.asarray(length_hessians(q, model))[:, :, 3:], axes=1)
        return -np.hstack((rows[1:].T, carriage_columns))

    if guess is None:
        z0 = np.array([tension_fixed] * 3 + [min(max(pose[0], lo), hi) for lo, hi in model.travel])
    else:
        z0 = np.array(list(guess[1][1:]) + list(guess[0][3:]))
    result = least_squares(lambda z: net_force(*unpack(z), model), z0, jac=jacobian, method="lm",
                           x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15)
    q, tensions = unpack(result.x)
    return [float(v) for v in q], [float(t) for t in tensions]


def segment_samples(pose0, pose1, model, tension_fixed, samples, guess=None):
    """The rows ``(x_c..., T..., alpha...)`` of the generator's statics on ``samples`` intervals of
    ``sigma`` from ``pose0`` to ``pose1`` (elastic cables), warm-started along the path; returns
    ``sigmas``, the rows and the last ``(q, tensions)``."""
    sigmas = np.linspace(0.0, 1.0, samples + 1)
    rows = []
    for sigma in sigmas:
        pose = [a + sigma * (b - a) for a, b in zip(pose0, pose1)]
        guess = equilibrium(pose, model, tension_fixed, guess)
        q, tensions = guess
        rows.append([*q[3:], *tensions, *pretensioned_joint_angles(q, tensions, [0.0] * 4, model)])
    return sigmas, rows, guess


def spline_coefficients(sigmas, rows):
    """Per interval, per quantity, ``CubicSpline``'s ``(c3, c2, c1, c0)`` (the plan's layout)."""
    spline = CubicSpline(sigmas, np.array(rows), axis=0)
    return [tuple(tuple(float(c) for c in quantity) for quantity in spline.c[:, j, :].T)
            for j in range(len(sigmas) - 1)]
