"""In-process reference simulations: the co-simulated loops computed with the same ``cdpr``
functions, in the same order, without FMI, to check that the co-simulation adds nothing."""
from collections.abc import Sequence
from typing import Any

import numpy as np

from cdpr.carriage import CarriageModel, elastic_derivative, pretensioned_joint_angles
from cdpr.control import computed_torque_force
from cdpr.integrators import rk4_step
from cdpr.pid_offset import integrate, pid_torques, preloaded_integrals
from cdpr.point_mass import PointMassModel, derivative
from cdpr.tension_distribution import tension_distribution
from cdpr.trajectory import circle_reference
from cdpr.trajectory_generation import Plan, reference


def point_mass_loop(plant: PointMassModel, controller: PointMassModel, kp: Sequence[float], kd: Sequence[float],
                    torque_bounds: Sequence[float], circle: Sequence[float], initial_state: Sequence[float],
                    step: float, n_steps: int, start_time: float = 0.0, delay: int = 0) -> dict[str, np.ndarray]:
    """Paper A's discrete loop: circle reference, computed-torque law, plant integrated by RK4.

    Parameters
    ----------
    plant, controller : cdpr.point_mass.PointMassModel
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
        Steps between the measurement and the torque it produces: 0 as in the ``ordered``
        co-simulation, 1 as in ``jacobi``.

    Returns
    -------
    dict
        ``time`` (s), ``state`` (n_steps + 1, 4), ``tau`` (n_steps + 1, n) applied from each point,
        ``saturated`` (n_steps + 1,) bool.
    """
    n = len(plant.anchors_x)
    lower, upper = [torque_bounds[0]] * n, [torque_bounds[1]] * n
    state, hint, pending = tuple(initial_state), None, None
    states, torques, saturation = [state], [], []
    reference_time = start_time
    for k in range(n_steps + 1):
        reference = circle_reference(reference_time, *circle)
        force, ux, uy = computed_torque_force(state, reference, kp, kd, controller)
        tau, saturated, hint = tension_distribution(ux, uy, force[0], force[1], lower, upper, hint)
        applied = tau if delay == 0 or pending is None else pending
        pending = tau
        torques.append(applied)
        saturation.append(saturated)
        if k == n_steps:
            break
        t = start_time + k * step
        state = rk4_step(derivative, state, step, applied, plant)
        states.append(state)
        reference_time = t + step          # the trajectory FMU's clock: current time + step size
    return {"time": start_time + step * np.arange(n_steps + 1), "state": np.array(states),
            "tau": np.array(torques), "saturated": np.array(saturation)}


def carriage_loop(model: CarriageModel, plan: Plan, controller: dict[str, Any],
                  start: tuple[Sequence[float], Sequence[float]], step: float, n_steps: int,
                  start_time: float = 0.0) -> dict[str, np.ndarray]:
    """Paper B's loop monolithic: the trajectory generator, the PID with offset and the whole robot
    (end-effector, winches and both carriages) under one RK4, elastic cables.

    The robot is :func:`cdpr.carriage.elastic_derivative` on ``(q, q', alpha, alpha')`` with the
    carriages among ``q``: the equations the co-simulation splits between the plant and carriage
    FMUs, integrated here without a split.

    Parameters
    ----------
    model : cdpr.carriage.CarriageModel
        With carriage masses, damping and elastic cables (or without carriages).
    plan : cdpr.trajectory_generation.Plan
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
    n = len(model.inertia)
    zeros = [0.0] * n
    state = (*q0, *[0.0] * len(q0), *pretensioned_joint_angles(q0, tensions0, zeros, model), *zeros)
    offsets = [model.drum_radius * controller["tension_offset"]] * n
    bounds = controller["tau_min"], controller["tau_max"]
    gains = controller["kp"], controller["ki"], controller["kd"]
    states, torques, integrals = [state], [], None
    reference_time = start_time
    n_q = len(q0)
    for k in range(n_steps + 1):
        _, _, _, tensions, alpha_ref, alpha_rate_ref = reference(plan, reference_time)
        if integrals is None:
            integrals = (preloaded_integrals(tensions, [controller["tension_offset"]] * n, model.drum_radius, gains[1])
                         if controller["preload"] else zeros)
        alpha, alpha_rate = state[2 * n_q:2 * n_q + n], state[2 * n_q + n:]
        errors = [r - a for r, a in zip(alpha_ref, alpha)]
        rates = [r - a for r, a in zip(alpha_rate_ref, alpha_rate)]
        tau, unclamped = pid_torques(errors, rates, integrals, *gains, offsets, *bounds)
        torques.append(tau)
        if k == n_steps:
            break
        integrals = integrate(integrals, errors, unclamped, *bounds, step)
        t = start_time + k * step
        state = rk4_step(elastic_derivative, state, step, tau, zeros, model)
        states.append(state)
        reference_time = t + step          # the trajectory FMU's clock: current time + step size
    return {"time": start_time + step * np.arange(n_steps + 1), "state": np.array(states),
            "tau": np.array(torques)}
