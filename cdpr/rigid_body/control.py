"""Paper A's computed-torque law (NCGPC and CTC, :mod:`cdpr.control`) on the planar rigid body: the wrench
its acceleration needs, distributed over the cable tensions within bounds, and the motor torques that
deliver them as the winches turn along the commanded motion.
"""
from collections.abc import Sequence

from cdpr.rigid_body.geometry import cable_motion
from cdpr.rigid_body.model import RigidBodyModel
from cdpr.tension_distribution.solvers import solve_tensions


def rigid_body_torques(state: Sequence[float], carriages: Sequence[float], reference: Sequence[float],
                       kp: Sequence[float], kd: Sequence[float], model: RigidBodyModel, method: str
                       ) -> tuple[list[float], list[float], list[float], bool]:
    """Motor torques of the computed-torque law on the planar rigid body (3 DOF), rigid-cable model.

    The desired acceleration ``a = X_r'' + K_D e' + K_P e`` (``e = X_r - X``, ``X = (x, y, delta)``)
    needs the cable wrench ``W = M_e a - W_g`` (``M_e = diag(m, m, I)``; in the plane a rigid body
    about its centre of mass has no velocity terms). The tensions ``T`` with ``A_e T = W`` within
    ``[tension_min, tension_max]`` come from :func:`cdpr.tension_distribution.solvers.solve_tensions` (``A_e`` the
    end-effector rows of ``-J_L^T``, :func:`cdpr.rigid_body.geometry.structure_matrices`). The winches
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
    model : cdpr.rigid_body.model.RigidBodyModel
        The controller's own (nominal) model; its ``tension_min``, ``tension_max`` bound the tensions.
    method : str
        One of :data:`cdpr.tension_distribution.solvers.METHODS`.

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
        then its best effort (:mod:`cdpr.tension_distribution.solvers`) and ``tau`` delivers them.

    Raises
    ------
    cdpr.rigid_body.errors.DomainError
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
