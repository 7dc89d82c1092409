"""In-process reference simulations: the co-simulated loops computed with the same ``cdpr``
functions, in the same order, without FMI, to check that the co-simulation adds nothing.

Every loop is :func:`sampled_loop`, the co-simulation's sample and hold, around its own controller
and plant.
"""
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from cdpr.integrators import rk4_step
from cdpr.pid_offset import integrate, pid_torques, preloaded_integrals
from cdpr.point_mass.control import computed_torque_force
from cdpr.point_mass.model import PointMassModel, derivative
from cdpr.rigid_body.control import rigid_body_torques
from cdpr.rigid_body.model import RigidBodyModel, elastic_derivative, pretensioned_joint_angles, rigid_derivative
from cdpr.tension_distribution.minimum_norm import tension_distribution
from cdpr.trajectory import circle_reference
from cdpr.trajectory_generation.plan import Plan, reference


def sampled_loop(control: Callable[[float, tuple], tuple[Sequence[float], Any]],
                 advance: Callable[[tuple, Sequence[float], float], tuple], state: Sequence[float], step: float,
                 n_steps: int, start_time: float = 0.0, delay: int = 0) -> dict[str, Any]:
    """The co-simulation's loop in process: at each communication point the controller reads the
    trajectory and the plant's state, and its inputs are held over the next step while the plant moves.

    Parameters
    ----------
    control : callable
        ``control(time, state) -> (inputs, outputs)`` at a communication point: the controller reading
        the trajectory at ``time`` (s; the trajectory FMU's clock, communication time + step size after
        the first step) and the plant's ``state``; ``inputs`` go to the plant, ``outputs`` are recorded.
    advance : callable
        ``advance(state, inputs, step) -> state``: the plant over one step with ``inputs`` held.
    state : sequence of float
        Plant state at ``start_time``.
    step : float
        Communication step = control period (s).
    n_steps : int
    start_time : float
        (s)
    delay : {0, 1}
        Steps between the measurement and the inputs it produces: 0 as in the ``ordered``
        co-simulation, 1 as in ``jacobi``.

    Returns
    -------
    dict
        ``time`` (n_steps + 1,) (s), ``state`` (n_steps + 1, len(state)), ``inputs`` (n_steps + 1, ...)
        applied from each point, ``outputs`` (list of n_steps + 1) as ``control`` returned them.
    """
    state, pending = tuple(state), None
    states, applied, outputs = [state], [], []
    reference_time = start_time
    for k in range(n_steps + 1):
        inputs, recorded = control(reference_time, state)
        held = inputs if delay == 0 or pending is None else pending
        pending = inputs
        applied.append(held)
        outputs.append(recorded)
        if k == n_steps:
            break
        t = start_time + k * step
        state = advance(state, held, step)
        states.append(state)
        reference_time = t + step          # the trajectory FMU's clock: current time + step size
    return {"time": start_time + step * np.arange(n_steps + 1), "state": np.array(states),
            "inputs": np.array(applied), "outputs": outputs}


def point_mass_loop(plant: PointMassModel, controller: PointMassModel, kp: Sequence[float], kd: Sequence[float],
                    torque_bounds: Sequence[float], circle: Sequence[float], initial_state: Sequence[float],
                    step: float, n_steps: int, start_time: float = 0.0, delay: int = 0) -> dict[str, np.ndarray]:
    """Paper A's discrete loop: circle reference, computed-torque law, plant integrated by RK4.

    Parameters
    ----------
    plant, controller : cdpr.point_mass.model.PointMassModel
        The simulated robot and the controller's own model of it.
    kp, kd : sequence of 2 float
        Gains per axis (1/s², 1/s); NCGPC's come from :func:`cdpr.control.ncgpc_gains`.
    torque_bounds : (float, float)
        Motor torque range (N m).
    circle : (radius, angular_acceleration, centre_x, centre_y)
        Reference parameters (m, rad/s², m, m).
    initial_state : (x, y, vx, vy)
        Plant state at ``start_time`` (m, m/s).
    step : float
        Communication step = control period = integration step (s).
    n_steps : int
    start_time : float
        (s)
    delay : {0, 1}
        As :func:`sampled_loop`: 0 for the ``ordered`` co-simulation, 1 for ``jacobi``.

    Returns
    -------
    dict
        ``time`` (s), ``state`` (n_steps + 1, 4), ``tau`` (n_steps + 1, n) applied from each point,
        ``saturated`` (n_steps + 1,) bool.
    """
    n = len(plant.anchors_x)
    lower, upper = [torque_bounds[0]] * n, [torque_bounds[1]] * n
    hint = None

    def control(time, state):
        nonlocal hint
        force, ux, uy = computed_torque_force(state, circle_reference(time, *circle), kp, kd, controller)
        tau, saturated, hint = tension_distribution((ux, uy), force, lower, upper, hint)
        return tau, saturated

    loop = sampled_loop(control, lambda state, tau, h: rk4_step(derivative, state, h, tau, plant),
                        initial_state, step, n_steps, start_time, delay)
    return {"time": loop["time"], "state": loop["state"], "tau": loop["inputs"],
            "saturated": np.array(loop["outputs"])}


def pid_offset_loop(model: RigidBodyModel, plan: Plan, controller: dict[str, Any],
                  start: tuple[Sequence[float], Sequence[float]], step: float, n_steps: int,
                  start_time: float = 0.0) -> dict[str, np.ndarray]:
    """Paper B's loop monolithic: the trajectory generator, the PID with offset and the whole robot
    (end-effector, winches and both carriages) under one RK4, elastic cables.

    The robot is :func:`cdpr.rigid_body.model.elastic_derivative` on ``(q, q', alpha, alpha')`` with the
    carriages among ``q``: the equations the co-simulation splits between the plant and carriage
    FMUs, integrated here without a split.

    Parameters
    ----------
    model : cdpr.rigid_body.model.RigidBodyModel
        With carriage masses, damping and elastic cables (or without carriages).
    plan : cdpr.trajectory_generation.plan.Plan
    controller : dict
        ``kp``, ``ki``, ``kd`` (per motor), ``tension_offset`` (N), ``tau_min``, ``tau_max`` (N m),
        ``preload`` (bool), as the PIDOffset parameters (no derivative filter).
    start : (q0, tensions0)
        Configuration at rest (m, rad) and the tensions the cables start with (N).
    step : float
        Control period = integration step (s).
    n_steps : int
    start_time : float
        (s)

    Returns
    -------
    dict
        ``time`` (s), ``state`` (n_steps + 1, 2 n_q + 2 n) and ``tau`` (n_steps + 1, n) applied from
        each point.
    """
    q0, tensions0 = start
    n, n_q = len(model.inertia), len(q0)
    zeros = [0.0] * n
    offsets = [model.drum_radius * controller["tension_offset"]] * n
    bounds = controller["tau_min"], controller["tau_max"]
    gains = controller["kp"], controller["ki"], controller["kd"]
    integrals = None

    def control(time, state):
        nonlocal integrals
        _, _, _, tensions, alpha_ref, alpha_rate_ref = reference(plan, time)
        if integrals is None:
            integrals = (preloaded_integrals(tensions, [controller["tension_offset"]] * n, model.drum_radius, gains[1])
                         if controller["preload"] else zeros)
        alpha, alpha_rate = state[2 * n_q:2 * n_q + n], state[2 * n_q + n:]
        errors = [r - a for r, a in zip(alpha_ref, alpha)]
        rates = [r - a for r, a in zip(alpha_rate_ref, alpha_rate)]
        tau, unclamped = pid_torques(errors, rates, integrals, *gains, offsets, *bounds)
        integrals = integrate(integrals, errors, unclamped, *bounds, step)      # for the next point
        return tau, None

    state = (*q0, *[0.0] * n_q, *pretensioned_joint_angles(q0, tensions0, zeros, model), *zeros)
    loop = sampled_loop(control, lambda state, tau, h: rk4_step(elastic_derivative, state, h, tau, zeros, model),
                        state, step, n_steps, start_time)
    return {"time": loop["time"], "state": loop["state"], "tau": loop["inputs"]}


def rigid_body_loop(plant: RigidBodyModel, controller: RigidBodyModel, kp: Sequence[float], kd: Sequence[float],
                    method: str, trajectory: Callable[[float], Sequence[float]], initial_state: Sequence[float],
                    step: float, n_steps: int, start_time: float = 0.0, elastic: bool = False,
                    delay: int = 0) -> dict[str, np.ndarray]:
    """NCGPC or CTC on a rigid-body robot: the trajectory, :func:`cdpr.rigid_body.control.rigid_body_torques` and
    the plant under RK4, sample and hold (:func:`sampled_loop`).

    The controller measures the pose and its rate, and the carriage positions where there are
    carriages; the plant is :func:`cdpr.rigid_body.model.rigid_derivative` on ``(q, q')`` or, with ``elastic``,
    :func:`cdpr.rigid_body.model.elastic_derivative` on ``(q, q', alpha, alpha')`` with the encoder zero at a
    free cable length of 0 (``alpha = -l / r``). With fixed anchors this is the co-simulated loop; with
    carriages, the carriages move under the same RK4 as the end-effector, where the co-simulation splits
    them off (:mod:`cdpr.rigid_body.split`).

    Parameters
    ----------
    plant, controller : cdpr.rigid_body.model.RigidBodyModel
        The simulated robot and the controller's own model of it (same cables and carriages).
    kp, kd : sequence of 3 float
        Gains per axis x, y, delta (1/s^2, 1/s); NCGPC's are ``ncgpc_gains(T, 2)[:2]`` on each axis.
    method : str
        Tension solver, one of :data:`cdpr.tension_distribution.solvers.METHODS`.
    trajectory : callable
        ``trajectory(time) -> (x_ref, y_ref, delta_ref, vx_ref, vy_ref, omega_ref, ax_ref, ay_ref,
        omega_dot_ref)`` (m, rad, m/s, rad/s, m/s^2, rad/s^2) at ``time`` (s).
    initial_state : sequence of float
        Plant state at ``start_time``: ``(q, q')``, with ``elastic`` ``(q, q', alpha, alpha')``.
    step : float
        Control period = communication step = integration step (s).
    n_steps : int
    start_time : float
        (s)
    elastic : bool
        Elastic cables (the plant's ``axial_stiffness``, ``axial_damping``) instead of rigid ones.
    delay : {0, 1}
        As :func:`sampled_loop`: 0 for the ``ordered`` co-simulation, 1 for ``jacobi``.

    Returns
    -------
    dict
        ``time`` (s), ``state`` (n_steps + 1, len(initial_state)), and from each point ``tau``
        (n_steps + 1, n) applied (N m), the controller's ``wrench`` (n_steps + 1, 3) (N, N m),
        ``tensions`` (n_steps + 1, n) (N) and ``saturated`` (n_steps + 1,) bool.
    """
    n_q = len(plant.mass)
    lengths0 = [0.0] * len(plant.inertia)

    def control(time, state):
        q, qd = state[:n_q], state[n_q:2 * n_q]
        wrench, tensions, tau, saturated = rigid_body_torques((*q[:3], *qd[:3]), q[3:], trajectory(time),
                                                              kp, kd, controller, method)
        return tau, (wrench, tensions, saturated)

    if elastic:
        def advance(state, tau, h):
            return rk4_step(elastic_derivative, state, h, tau, lengths0, plant)
    else:
        def advance(state, tau, h):
            return rk4_step(rigid_derivative, state, h, tau, plant)
    loop = sampled_loop(control, advance, initial_state, step, n_steps, start_time, delay)
    wrenches, tensions, saturated = zip(*loop["outputs"])
    return {"time": loop["time"], "state": loop["state"], "tau": loop["inputs"], "wrench": np.array(wrenches),
            "tensions": np.array(tensions), "saturated": np.array(saturated)}
