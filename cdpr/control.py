"""Paper A's control laws: NCGPC (eq. 26-33) and computed-torque control (eq. 34-36), on paper A's
point mass and on the planar rigid body.

Both produce the virtual force ``F_V = M_eq(X) [K_P e + K_D e' + X_r''] + N(X, X')`` with
``e = X_r - X`` and ``N`` the drift of :func:`cdpr.point_mass.mass_matrix_and_drift`, which holds the
nominal model's weight (``- r m g``, zero on paper A's horizontal plane); NCGPC takes its gains
from the prediction horizon (eq. 28), CTC from the user. With ``K_P = 10/(3T^2)`` and
``K_D = 10/(4T)`` the two are the same controller. On the point mass the force is distributed over
the motor torques directly (:func:`distributed_torques`); on the rigid body the law asks for a
wrench, distributes it over cable tensions and adds the winches' own dynamics
(:func:`rigid_body_torques`).
"""
import math
from collections.abc import Sequence

from cdpr.carriage import CarriageModel, cable_motion
from cdpr.point_mass import PointMassModel, mass_matrix_and_drift
from cdpr.tension_distribution import tension_distribution
from cdpr.tension_floats import solve_tensions

RELATIVE_DEGREE = 2  # of the point mass with torque inputs: position, then acceleration


def ncgpc_gains(horizon: float, rho: int) -> list[float]:
    """NCGPC gains of eq. (28): ``K_j = rho! (2 rho + 1) / (T^(rho - j) j! (rho + j + 1))``.

    Parameters
    ----------
    horizon : float
        Prediction horizon ``T`` (s), > 0.
    rho : int
        Relative degree, 1 to 4 (the Taylor expansion of the predicted error stops at ``rho``).

    Returns
    -------
    list of float
        ``[K_0, ..., K_rho]`` (units s^(j - rho)); ``K_rho = 1``.
    """
    if not (isinstance(rho, int) and 1 <= rho <= 4):
        raise ValueError(f"rho = {rho!r}: NCGPC gains are defined for integer relative degree 1 to 4")
    if not horizon > 0.0:
        raise ValueError(f"horizon = {horizon!r} s must be > 0")
    return [math.factorial(rho) * (2 * rho + 1)
            / (horizon ** (rho - j) * math.factorial(j) * (rho + j + 1)) for j in range(rho + 1)]


def error_dynamics_poles(gains: Sequence[float]) -> list[complex]:
    """Roots of ``s^rho + K_(rho-1) s^(rho-1) + ... + K_0`` (1/s): the closed-loop error poles (eq. 33)."""
    import numpy  # analysis only, not in the control loop

    return [complex(p) for p in numpy.roots(list(reversed(gains)))]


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
    model : cdpr.point_mass.PointMassModel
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
    within bounds by :func:`cdpr.tension_distribution.tension_distribution`.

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
    tau, saturated, active_set = tension_distribution(ux, uy, f1, f2, lower, upper, hint)
    return (f1, f2), tau, saturated, active_set


def rigid_body_torques(state: Sequence[float], carriages: Sequence[float], reference: Sequence[float],
                       kp: Sequence[float], kd: Sequence[float], model: CarriageModel, method: str
                       ) -> tuple[list[float], list[float], list[float], bool]:
    """Motor torques of the computed-torque law on the planar rigid body (3 DOF), rigid-cable model.

    The desired acceleration ``a = X_r'' + K_D e' + K_P e`` (``e = X_r - X``, ``X = (x, y, delta)``)
    needs the cable wrench ``W = M_e a - W_g`` (``M_e = diag(m, m, I)``; in the plane a rigid body
    about its centre of mass has no velocity terms). The tensions ``T`` with ``A_e T = W`` within
    ``[tension_min, tension_max]`` come from :func:`cdpr.tension_floats.solve_tensions` (``A_e`` the
    end-effector rows of ``-J_L^T``, :func:`cdpr.carriage.structure_matrices`). The winches
    ``J alpha'' + b_m alpha' = tau - r T`` must then turn as the commanded motion implies,
    ``alpha' = -L'/r`` and ``alpha'' = -(J_L a + q'^T H q')/r``::

        tau = r T - (J (J_L a + q'^T H q') + b_m J_L q') / r

    With rigid cables, fixed anchors, the controller's model equal to the plant and the law applied
    continuously, this makes ``X'' = a`` exactly: the error obeys ``e'' + K_D e' + K_P e = 0`` on
    each axis. When no tensions within the bounds produce ``W`` (saturated), ``a`` in the winch terms
    is the acceleration the solver's best effort produces, ``M_e^-1 (A_e T + W_g)``: the plant's
    cables then carry ``T``, within their bounds, rather than what the unattainable ``a`` would ask.

    Carriages are taken as measured and at rest: ``q = (X, x_c)``, ``q' = (X', 0)``, carriage
    accelerations 0. The torques then omit, per cable, ``(J (s_i - u_ix) a_c + b_m (s_i - u_ix) v_c) / r``
    and the carriage-velocity terms of ``q'^T H q'``: the plant's tensions differ from ``T`` by that
    over ``r``, a wrench error the feedback has to reject. Along the carriage motion of paper B's Cases
    I-VI (carriages up to 0.27 m/s, 0.16 m/s^2) that is up to 1.0 N per cable, mostly the winch damping.

    Parameters
    ----------
    state : sequence of 6 float
        Measured ``(x, y, delta, vx, vy, omega)`` (m, rad, m/s, rad/s).
    carriages : sequence of float
        Measured carriage positions ``x_c`` (m), one per carriage of ``model``; empty for fixed anchors.
    reference : sequence of 9 float
        ``(x_ref, y_ref, delta_ref, vx_ref, vy_ref, omega_ref, ax_ref, ay_ref, omega_dot_ref)``
        (m, rad, m/s, rad/s, m/s^2, rad/s^2).
    kp, kd : sequence of 3 float
        Diagonal gains per axis x, y, delta (1/s^2, 1/s).
    model : cdpr.carriage.CarriageModel
        The controller's own (nominal) model; its ``tension_min``, ``tension_max`` bound the tensions.
    method : str
        One of :data:`cdpr.tension_floats.METHODS`.

    Returns
    -------
    wrench : list of 3 float
        ``W`` (N, N, N m), the wrench asked of the cables.
    tensions : list of n float
        ``T`` (N), within the bounds.
    tau : list of n float
        Motor torques (N m, positive winding in).
    saturated : bool
        True when the solver found no tensions within the bounds that produce ``W``; ``tensions`` are
        then its best effort (:mod:`cdpr.tension_floats`) and ``tau`` delivers them.

    Raises
    ------
    cdpr.point_mass.DomainError
        Where the cable geometry does not hold (a distal anchor on its anchor or pulley).
    ValueError
        On an unknown ``method``.
    """
    n = len(model.inertia)
    pose, rates = state[:3], state[3:]
    acceleration = [k_p * (p_ref - p) + k_d * (v_ref - v) + a_ref for k_p, k_d, p, v, p_ref, v_ref, a_ref
                    in zip(kp, kd, pose, rates, reference[:3], reference[3:6], reference[6:])]
    wrench = [m * a - g for m, a, g in zip(model.mass, acceleration, model.gravity)]
    motion = cable_motion((*pose, *carriages), (*rates, *(0.0 for _ in carriages)), model)
    structure = [[0.0] * n for _ in range(3)]
    for i, (entries, _, _) in enumerate(motion):
        for p, a in entries:
            if p < 3:
                structure[p][i] = -a
    tensions, solved = solve_tensions(structure, wrench, [model.tension_min] * n, [model.tension_max] * n, method)
    if not solved:
        # the winches deliver the best effort as the end-effector moves under it, not as asked
        acceleration = [(sum(a * t for a, t in zip(row, tensions)) + g) / m
                        for row, g, m in zip(structure, model.gravity, model.mass)]
    r = model.drum_radius
    tau = []
    for (entries, rate, convective), tension, j, b in zip(motion, tensions, model.inertia, model.motor_damping):
        length_acceleration = convective
        for p, a in entries:
            if p < 3:
                length_acceleration += a * acceleration[p]
        tau.append(r * tension - (j * length_acceleration + b * rate) / r)
    return wrench, tensions, tau, not solved
