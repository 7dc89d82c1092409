"""A planar rigid body on 4 to 8 cables driven by frame winches (paper B's robot, and any rigid_body
robot file), each cable either over a pulley on a passive carriage (paper B's novel scheme, Figure 1b)
or straight from a fixed anchor (the conventional scheme, Figure 1a).

Generalized coordinates ``q = (x, y, delta, x_c1, ...)``: the end-effector pose, then the position of
each carriage along its horizontal guide (the FMUs' ``x_c[1..k]``: lower, upper for paper B; none for
the conventional scheme). A cable enters the model only through its length ``L_i(q)`` and the Jacobian ``J_L = dL/dq``:
the cable forces on the mechanism are ``-J_L^T T``, whose end-effector rows are the structure matrix
``A_e^T`` of eq. (12) and whose carriage rows are ``A_c`` of eq. (15) (:mod:`cdpr.rigid_body.geometry`).

Dynamics
--------
Motor angles ``alpha_i = (L0_i - L_i) / r`` (positive winding in, the opposite sign to the printed
eq. 8), motors ``J alpha'' + b_m alpha' = tau - r T``, mechanism ``M q'' + D q' = W - J_L^T T`` with
``M = diag(m_e, m_e, I_e, m_c, ...)``, ``D = diag(0, 0, 0, b_c, ...)``. Rigid cables eliminate ``T``::

    [M + J_L^T (J/r^2) J_L] q'' = -J_L^T tau / r - J_L^T (J/r^2) J_L' q' - J_L^T (b_m/r^2) J_L q' - D q' + W

Elastic cables keep the motor angles as states: ``T_i = max(0, EA/l_i s_i + c s_i')`` while the
stretch ``s_i = L_i - l_i`` over the unstretched length ``l_i = L0_i - r alpha_i`` is positive, 0 (slack)
otherwise.

Everything below runs at every integrator stage, so it is written on plain floats: numpy's call
overhead dominates on these 4x5 matrices (measured: the rigid-cable derivative takes 22 us on floats,
48 us vectorised with numpy). The co-simulation splits this model at the carriages
(:mod:`cdpr.rigid_body.split`, whose C twin is ``kernels.c``).
"""
import math
from collections import namedtuple
from collections.abc import Sequence

from cdpr.rigid_body.errors import DomainError
from cdpr.rigid_body.geometry import JacobianEntries, cable_geometry, cable_lengths, cable_motion, jacobian_entries
from cdpr.robot import RigidBodyRobot

RigidBodyModel = namedtuple("RigidBodyModel", (
    "mass damping gravity "
    "coordinate pulley_x pulley_y winch_x run_direction run_side pulley_radius distal_x distal_y "
    "inertia motor_damping drum_radius "
    "tension_min tension_max travel axial_stiffness axial_damping"))
RigidBodyModel.__doc__ = """Parameters of a rigid-body robot, with or without carriages, flattened for the hot path.

Per generalized coordinate of ``q``: ``mass`` (kg, kg m^2 for delta), viscous ``damping`` (N s/m),
``gravity`` (generalized weight, N). Per cable: ``coordinate`` (index of its carriage in ``q``, -1 for a
fixed anchor), pulley centre ``pulley_x`` (m, at carriage position 0) and ``pulley_y`` (m), ``winch_x``
(m), ``run_direction`` s_i and ``run_side`` n_i (+-1), ``pulley_radius`` r_p (m, 0 for a fixed anchor),
distal anchor ``distal_x, distal_y`` (m, end-effector frame). Per winch: ``inertia`` J (kg m^2),
``motor_damping`` b_m (N m s); ``drum_radius`` r (m). Limits: ``tension_min, tension_max`` (N),
``travel`` ((min, max) per carriage, m). Elastic cables: ``axial_stiffness`` EA (N), ``axial_damping``
(N s/m), None for rigid-only robots."""


def rigid_body_model(robot: RigidBodyRobot) -> RigidBodyModel:
    """Build the :class:`RigidBodyModel` of a rigid-body robot from :func:`cdpr.robot.load_robot`
    (passive carriages when its ``carriages`` are not empty, fixed anchors otherwise)."""
    ee, carriages, cables, winches = robot.end_effector, robot.carriages, robot.cables, robot.winches
    gx, gy = robot.gravity
    n = len(cables.distal_anchors)
    if carriages:
        coordinate = tuple(3 + k for k in cables.carriage)
        pulley_x = tuple(v[0] for v in cables.pulley_offsets)
        pulley_y = tuple(carriages[k].guide_y + v[1] for k, v in zip(cables.carriage, cables.pulley_offsets))
        winch_x = tuple(a[0] for a in cables.anchors)
        # the loader checked that neither sign changes over the travel: take them at its middle
        run_direction = tuple(math.copysign(1.0, px + 0.5 * sum(carriages[k].travel) - wx)
                              for px, k, wx in zip(pulley_x, cables.carriage, winch_x))
        run_side = tuple(math.copysign(1.0, a[1] - py) for a, py in zip(cables.anchors, pulley_y))
        pulley_radius = cables.pulley_radius
    else:
        coordinate = (-1,) * n
        pulley_x = winch_x = tuple(a[0] for a in cables.anchors)
        pulley_y = tuple(a[1] for a in cables.anchors)
        run_direction = run_side = (1.0,) * n
        pulley_radius = 0.0
    return RigidBodyModel(
        mass=(ee.mass, ee.mass, ee.inertia, *(c.mass for c in carriages)),
        damping=(0.0, 0.0, 0.0, *(c.damping for c in carriages)),
        gravity=(ee.mass * gx, ee.mass * gy, 0.0, *(c.mass * gx for c in carriages)),
        coordinate=coordinate, pulley_x=pulley_x, pulley_y=pulley_y, winch_x=winch_x,
        run_direction=run_direction, run_side=run_side, pulley_radius=pulley_radius,
        distal_x=tuple(b[0] for b in cables.distal_anchors),
        distal_y=tuple(b[1] for b in cables.distal_anchors),
        inertia=tuple(winches.inertia), motor_damping=tuple(winches.damping),
        drum_radius=winches.drum_radius,
        tension_min=cables.tension_min, tension_max=cables.tension_max,
        travel=tuple(tuple(c.travel) for c in carriages),
        axial_stiffness=cables.axial_stiffness, axial_damping=cables.axial_damping)


def solve_spd(matrix: Sequence[Sequence[float]], rhs: Sequence[float]) -> list[float]:
    """Solve ``matrix z = rhs`` for a small symmetric positive definite matrix (Cholesky, plain floats)."""
    n = len(rhs)
    lower = [[0.0] * n for _ in range(n)]
    for i in range(n):
        row_i = lower[i]
        for j in range(i + 1):
            row_j = lower[j]
            s = matrix[i][j]
            for p in range(j):
                s -= row_i[p] * row_j[p]
            if i == j:
                if not s > 0.0:
                    raise DomainError("mass matrix is not positive definite")
                row_i[i] = math.sqrt(s)
            else:
                row_i[j] = s / row_j[j]
    z = list(rhs)
    for i in range(n):
        s = z[i]
        for p in range(i):
            s -= lower[i][p] * z[p]
        z[i] = s / lower[i][i]
    for i in reversed(range(n)):
        s = z[i]
        for p in range(i + 1, n):
            s -= lower[p][i] * z[p]
        z[i] = s / lower[i][i]
    return z


def _rigid_acceleration(q: Sequence[float], qd: Sequence[float], tau: Sequence[float], model: RigidBodyModel
                        ) -> tuple[list[float], list[JacobianEntries], list[float], list[float]]:
    """``q''`` of the rigid-cable equation, with per cable the Jacobian entries, ``dL/dt`` and ``J_L' q'``."""
    n_q = len(q)
    r = model.drum_radius
    matrix = [[0.0] * n_q for _ in range(n_q)]
    rhs = [w - c * v for w, c, v in zip(model.gravity, model.damping, qd)]
    for p in range(n_q):
        matrix[p][p] = model.mass[p]
    jacobian, rates, convective = [], [], []
    for (entries, rate, conv), j, b, t in zip(cable_motion(q, qd, model), model.inertia, model.motor_damping, tau):
        reflected = j / (r * r)
        for p, a in entries:
            scaled = reflected * a
            matrix_p = matrix[p]
            for s, c in entries:
                matrix_p[s] += scaled * c
        force = (t + (j * conv + b * rate) / r) / r
        for p, a in entries:
            rhs[p] -= a * force
        jacobian.append(entries)
        rates.append(rate)
        convective.append(conv)
    return solve_spd(matrix, rhs), jacobian, rates, convective


def rigid_derivative(state: Sequence[float], tau: Sequence[float], model: RigidBodyModel) -> tuple[float, ...]:
    """Derivative of ``state = (q, q')`` under constant motor torques ``tau`` (N m, positive winding in).

    The rigid-cable equation of the module docstring; for :func:`cdpr.integrators.rk4_step`.
    """
    n_q = len(model.mass)
    qd = state[n_q:]
    qdd, _, _, _ = _rigid_acceleration(state[:n_q], qd, tau, model)
    return (*qd, *qdd)


def rigid_tensions(state: Sequence[float], tau: Sequence[float], model: RigidBodyModel) -> list[float]:
    """Cable tensions ``T = (tau - J alpha'' - b_m alpha') / r`` (N) of the rigid-cable model at ``(q, q')``.

    A negative value means the model needed the cable to push: a real cable would go slack.
    """
    n_q = len(model.mass)
    q, qd = state[:n_q], state[n_q:]
    qdd, jacobian, rates, convective = _rigid_acceleration(q, qd, tau, model)
    r = model.drum_radius
    tensions = []
    for entries, rate, conv, j, b, t in zip(jacobian, rates, convective,
                                             model.inertia, model.motor_damping, tau):
        length_acc = conv
        for p, a in entries:
            length_acc += a * qdd[p]
        tensions.append((t + (j * length_acc + b * rate) / r) / r)
    return tensions


def _elastic_tensions(q: Sequence[float], qd: Sequence[float], alpha: Sequence[float], alpha_rate: Sequence[float],
                      lengths0: Sequence[float], model: RigidBodyModel
                      ) -> tuple[list[float], list[bool], list[JacobianEntries]]:
    """Tensions, slack flags and Jacobian entries of the elastic cables."""
    r = model.drum_radius
    stiffness, damping = _axial_stiffness(model), model.axial_damping
    tensions, slack, jacobian = [], [], []
    for g, k, sd, a, a_rate, l0 in zip(cable_geometry(q, model), model.coordinate, model.run_direction,
                                       alpha, alpha_rate, lengths0):
        entries = jacobian_entries(g, k, sd)
        unstretched = l0 - r * a
        if not unstretched > 0.0:
            raise DomainError(f"unstretched cable length {unstretched:.6g} m: "
                              f"the winch wound in the whole cable")
        stretch = g[0] - unstretched
        stretch_rate = r * a_rate
        for p, c in entries:
            stretch_rate += c * qd[p]
        tension = max(0.0, stiffness / unstretched * stretch + damping * stretch_rate) if stretch > 0.0 else 0.0
        tensions.append(tension)
        slack.append(tension == 0.0)
        jacobian.append(entries)
    return tensions, slack, jacobian


def _axial_stiffness(model: RigidBodyModel) -> float:
    if model.axial_stiffness is None:
        raise ValueError("the robot description gives no elastic cable (cables.axial_stiffness)")
    return model.axial_stiffness


def _split_elastic(state: Sequence[float], model: RigidBodyModel
                   ) -> tuple[Sequence[float], Sequence[float], Sequence[float], Sequence[float]]:
    n_q, n = len(model.mass), len(model.inertia)
    return state[:n_q], state[n_q:2 * n_q], state[2 * n_q:2 * n_q + n], state[2 * n_q + n:]


def elastic_tensions(state: Sequence[float], lengths0: Sequence[float], model: RigidBodyModel
                     ) -> tuple[list[float], list[bool]]:
    """Tensions (N) and slack flags of the elastic cables at ``state = (q, q', alpha, alpha')``.

    Parameters
    ----------
    state : sequence of float
        ``q``, ``q'``, motor angles ``alpha`` (rad, positive winding in) and rates (rad/s).
    lengths0 : sequence of float
        Unstretched cable lengths at ``alpha = 0`` (m).
    model : RigidBodyModel
        With ``axial_stiffness`` and ``axial_damping``.

    Returns
    -------
    tensions : list of float
        ``max(0, EA/l s + c s')`` for a stretched cable, 0 for a slack one (N).
    slack : list of bool
        True where the cable carries no tension.
    """
    tensions, slack, _ = _elastic_tensions(*_split_elastic(state, model), lengths0, model)
    return tensions, slack


def elastic_derivative(state: Sequence[float], tau: Sequence[float], lengths0: Sequence[float],
                       model: RigidBodyModel) -> tuple[float, ...]:
    """Derivative of ``state = (q, q', alpha, alpha')``, elastic cables, constant torques ``tau`` (N m).

    ``M q'' = W - D q' - J_L^T T`` and ``J alpha'' = tau - b_m alpha' - r T``;
    for :func:`cdpr.integrators.rk4_step`.
    """
    q, qd, alpha, alpha_rate = _split_elastic(state, model)
    tensions, _, jacobian = _elastic_tensions(q, qd, alpha, alpha_rate, lengths0, model)
    force = [w - c * v for w, c, v in zip(model.gravity, model.damping, qd)]
    for entries, tension in zip(jacobian, tensions):
        for p, a in entries:
            force[p] -= a * tension
    r = model.drum_radius
    return (*qd, *(f / m for f, m in zip(force, model.mass)), *alpha_rate,
            *((t - b * w - r * tension) / j
              for t, b, w, tension, j in zip(tau, model.motor_damping, alpha_rate, tensions, model.inertia)))


def pretensioned_joint_angles(q: Sequence[float], tensions: Sequence[float], lengths0: Sequence[float],
                              model: RigidBodyModel) -> list[float]:
    """Motor angles (rad) at which elastic cables at rest at ``q`` carry ``tensions`` (N).

    The stretch ``T l / EA`` on the unstretched length ``l = L / (1 + T/EA)``, and ``alpha = (L0 - l) / r``:
    with the static tensions this starts the elastic model in equilibrium.
    """
    stiffness = _axial_stiffness(model)
    return [(l0 - length / (1.0 + t / stiffness)) / model.drum_radius
            for l0, length, t in zip(lengths0, cable_lengths(q, model), tensions)]
