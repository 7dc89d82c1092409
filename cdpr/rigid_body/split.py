"""A rigid-body robot with carriages (paper B's) split in two at the carriages, for co-simulation: the
plant (end-effector and winches on elastic cables) and the carriages (``m_c x'' + b_c x' = F`` along
their guides).

Why elastic cables
------------------
With rigid cables the carriage acceleration enters the tensions (``T = (tau - J alpha'' - b alpha') /
r`` and ``alpha''`` follows the carriage): the two halves would form an algebraic loop through the
carriage mass. Elastic cables make the tensions a function of positions and velocities only, so the
plant computes the forces on the carriages from their motion, and the carriages their motion from
the forces: positions from the masses, forces from the springs.

What is exchanged, and why
--------------------------
The cables are stiff (``EA / l`` about 1e5 N/m against a 3 kg carriage), so values held constant over
a 1 ms step leave errors that the lightly damped mechanism mode (the one degree of freedom the four
cable lengths leave free) accumulates. Each side therefore hands over its values with their first
time derivative:

- carriages -> plant: position ``x_c``, velocity ``v_c`` and acceleration ``a_c`` at the
  communication point; the plant moves each carriage along ``x_c + v_c s + a_c s^2 / 2`` during
  its step (``s`` the time since the step's start);
- plant -> carriages: the horizontal cable force ``F_c`` and its rate ``dF_c/dt`` along the
  present motion of both halves; the carriage solves ``m_c x'' + b_c x' = F_c + (dF_c/dt) s``.

The carriage's ``a_c`` is its prediction for the end of its step, ``(F_c + h dF_c/dt - b_c v_c) /
m_c``, a function of its state alone: no direct feedthrough, no algebraic loop. The force rate needs
the carriage acceleration (through the cable damping), which is why ``a_c`` is exchanged.

The carriages also hand over the time their values hold at, and the plant moves them from there to
its own time (``s`` then starts at that lag). A master that sets the plant's inputs before reading
its forces (our ordered scheme) gives a lag of 0; the parallel (Jacobi) scheme reads the forces
before the new carriage values are set, a lag of one step, which uncorrected feeds each carriage a
force computed at its previous position: with ``EA / l`` that stiff, a negative damping of about
``K h`` that the run does not survive (a carriage reaches its guide limit within a second).

The cable model is :func:`cdpr.rigid_body.model.elastic_derivative`'s; :func:`plant_derivative` evaluates
it for the end-effector and winches on plain floats in one pass over the cables (it runs at every RK4
stage). Its C twin is ``kernels.c`` (arrays as :mod:`cdpr.rigid_body.layout` lays them out);
:mod:`cdpr.rigid_body` exports the one that runs.
"""
import math
from collections.abc import Sequence
from math import atan2, cos, sin, sqrt
from typing import NamedTuple

from cdpr.integrators import rk4_step_from
from cdpr.rigid_body.errors import DomainError
from cdpr.rigid_body.layout import ON_PULLEY
from cdpr.rigid_body.model import RigidBodyModel

# (carriage, pulley_x, pulley_y, winch_x, run_direction, run_side, distal_x, distal_y, unstretched0, inertia,
# motor_damping): SplitPlant.cables
SplitCable = tuple[int, float, float, float, float, float, float, float, float, float, float]
# (tension, u_x, u_y, moment arm, carriage, run direction, transverse speed, tangent length, R b_i . u_i,
# stretch, unstretched length, stretch rate, length): a cable of _evaluate's details
CableDetail = tuple[float, float, float, float, int, float, float, float, float, float, float, float, float]
# cable_state's detail: the cables' details and the end-effector's accelerations under zero torques
Detail = tuple[list[CableDetail], float, float, float]


class SplitPlant(NamedTuple):
    """The plant half of the split, flattened for the hot path.

    ``cables``: per cable ``(carriage, pulley_x, pulley_y, winch_x, run_direction, run_side, distal_x,
    distal_y, unstretched0, inertia, motor_damping)``, with ``carriage`` the index of its carriage (-1 for a
    fixed anchor) and ``unstretched0`` the unstretched length at ``alpha = 0`` (m); ``mass`` (kg) and
    ``inertia`` (kg m^2) of the end-effector, its weight ``gravity_x, gravity_y`` (N); ``pulley_radius``,
    ``drum_radius`` (m); cable ``axial_stiffness`` EA (N) and ``axial_damping`` (N s/m); ``n_carriages``."""

    cables: tuple[SplitCable, ...]
    mass: float
    inertia: float
    gravity_x: float
    gravity_y: float
    pulley_radius: float
    drum_radius: float
    axial_stiffness: float
    axial_damping: float
    n_carriages: int


def split_plant(model: RigidBodyModel, lengths0: Sequence[float]) -> SplitPlant:
    """The :class:`SplitPlant` of a :class:`cdpr.rigid_body.model.RigidBodyModel` with elastic cables.

    Parameters
    ----------
    model : cdpr.rigid_body.model.RigidBodyModel
        With ``axial_stiffness`` and ``axial_damping``.
    lengths0 : sequence of float
        Unstretched cable lengths at ``alpha = 0`` (m).
    """
    if model.axial_stiffness is None:
        raise ValueError("the split needs elastic cables (axial_stiffness)")
    cables = tuple((k - 3 if k >= 0 else -1, px, py, wx, sd, side, bx, by, l0, j, b)
                   for k, px, py, wx, sd, side, bx, by, l0, j, b in zip(
                       model.coordinate, model.pulley_x, model.pulley_y, model.winch_x, model.run_direction,
                       model.run_side, model.distal_x, model.distal_y, lengths0, model.inertia,
                       model.motor_damping))
    return SplitPlant(cables, model.mass[0], model.mass[2], model.gravity[0], model.gravity[1],
                      model.pulley_radius, model.drum_radius, model.axial_stiffness, model.axial_damping,
                      len(model.mass) - 3)


def _evaluate(state: Sequence[float], tau: Sequence[float], s: float, carriages: Sequence[float], plant: SplitPlant,
              details: list[CableDetail] | None = None) -> tuple[float, float, float, list[float]]:
    """Accelerations ``(x'', y'', delta'', [alpha''...])`` at ``state``, ``s`` seconds into a step.

    ``details``, a list, receives per cable ``(tension, u_x, u_y, moment arm, carriage, run
    direction, transverse speed, tangent length, R b_i . u_i, stretch, unstretched length, stretch
    rate, length)`` for :func:`force_rates` and :func:`cable_state`.
    """
    x, y, delta, vx, vy, omega = state[:6]
    n = len(plant.cables)
    c, si = cos(delta), sin(delta)
    radius, r = plant.pulley_radius, plant.drum_radius
    radius2 = radius * radius
    stiffness, damping = plant.axial_stiffness, plant.axial_damping
    n_c = plant.n_carriages
    # carriage positions and velocities s into the step; a fixed anchor (index -1) reads the 0 appended
    half = 0.5 * s
    moving = tuple(zip(carriages[:n_c], carriages[n_c:2 * n_c], carriages[2 * n_c:]))
    positions = [xc + s * (v + half * a) for xc, v, a in moving] + [0.0]
    velocities = [v + s * a for _, v, a in moving] + [0.0]
    fx, fy, moment = plant.gravity_x, plant.gravity_y, 0.0
    motor = []
    for (k, px, py, wx, sd, side, bx, by, l0, j, b), alpha, alpha_rate, t in zip(
            plant.cables, state[6:6 + n], state[6 + n:6 + 2 * n], tau):
        rbx = c * bx - si * by
        rby = si * bx + c * by
        cx = px + positions[k]
        vc = velocities[k]
        dx = x + rbx - cx
        dy = y + rby - py
        d2 = dx * dx + dy * dy
        tangent2 = d2 - radius2
        if not tangent2 > ON_PULLEY:
            raise DomainError(f"distal anchor ({x + rbx:.6g}, {y + rby:.6g}) m is on the pulley "
                              f"or anchor at ({cx:.6g}, {py:.6g}) m")
        tangent = sqrt(tangent2)
        length = sd * (cx - wx) + tangent
        if radius > 0.0:
            # wrap = asin(r_p / |d|) + atan2(-n_i d_y, s_i d_x) (cdpr.rigid_body.geometry), as one atan2
            sdx, ndy = sd * dx, side * dy
            wrap = atan2(radius * sdx - tangent * ndy, tangent * sdx + radius * ndy)
            if wrap < 0.0:
                raise DomainError(f"distal anchor ({x + rbx:.6g}, {y + rby:.6g}) m is behind the run of "
                                  f"its cable onto the pulley at ({cx:.6g}, {py:.6g}) m")
            length += radius * wrap
            turn = radius * sd * side
            ux = (tangent * dx + turn * dy) / d2
            uy = (tangent * dy - turn * dx) / d2
        else:
            ux, uy = dx / tangent, dy / tangent
        # velocity of B_i relative to the pulley centre: along u_i it lengthens the free segment
        ddx = vx - omega * rby - vc
        ddy = vy + omega * rbx
        unstretched = l0 - r * alpha
        if not unstretched > 0.0:
            raise DomainError(f"unstretched cable length {unstretched:.6g} m: the winch wound in the whole cable")
        stretch = length - unstretched
        stretch_rate = ux * ddx + uy * ddy + sd * vc + r * alpha_rate
        tension = stiffness / unstretched * stretch + damping * stretch_rate if stretch > 0.0 else 0.0
        if tension < 0.0:
            tension = 0.0
        arm = rbx * uy - rby * ux
        fx -= ux * tension
        fy -= uy * tension
        moment -= arm * tension
        motor.append((t - b * alpha_rate - r * tension) / j)
        if details is not None:
            details.append((tension, ux, uy, arm, k, sd, ux * ddy - uy * ddx, tangent, ux * rbx + uy * rby,
                            stretch, unstretched, stretch_rate, length))
    return fx / plant.mass, fy / plant.mass, moment / plant.inertia, motor


def plant_derivative(state: Sequence[float], tau: Sequence[float], carriages: Sequence[float], plant: SplitPlant
                     ) -> tuple[float, ...]:
    """Derivative of the plant state ``(x, y, delta, x', y', delta', alpha..., alpha'..., s)``.

    Parameters
    ----------
    state : sequence of float
        End-effector pose (m, m, rad) and rates, motor angles (rad, positive winding in) and rates,
        and last ``s``, the time since the step's start (s), whose derivative is 1.
    tau : sequence of float
        Motor torques (N m), held over the step.
    carriages : sequence of float
        ``x_c..., v_c..., a_c...`` of the carriages at the step's start (m, m/s, m/s^2); empty for
        fixed anchors.
    plant : SplitPlant
    """
    ax, ay, angular, motor = _evaluate(state, tau, state[-1], carriages, plant)
    n = len(plant.cables)
    return (state[3], state[4], state[5], ax, ay, angular, *state[6 + n:6 + 2 * n], *motor, 1.0)


def plant_step(state: Sequence[float], tau: Sequence[float], carriages: Sequence[float], h: float, plant: SplitPlant,
               detail: Detail | None = None, lag: float = 0.0) -> tuple[float, ...]:
    """Advance the plant state ``(pose, rates, alpha, alpha')`` by ``h`` seconds (RK4, ode4).

    ``detail``, :func:`cable_state`'s for this state, carriages and ``lag``, saves the first stage;
    ``lag`` (s) is how long before the step's start the carriage values held.
    """
    state = (*state, lag)
    if detail is None:
        k1 = plant_derivative(state, tau, carriages, plant)
    else:
        details, ax, ay, angular = detail
        n, r = len(plant.cables), plant.drum_radius
        k1 = (state[3], state[4], state[5], ax, ay, angular, *state[6 + n:6 + 2 * n],
              *[(t - b * w - r * d[0]) / j for d, (*_, j, b), t, w in zip(details, plant.cables, tau,
                                                                          state[6 + n:6 + 2 * n])], 1.0)
    return rk4_step_from(k1, plant_derivative, state, h, tau, carriages, plant)[:-1]


def cable_state(state: Sequence[float], carriages: Sequence[float], plant: SplitPlant, lag: float = 0.0
                ) -> tuple[list[float], list[float], list[float], Detail]:
    """The cables at a communication point: what does not depend on the motor torques.

    Parameters
    ----------
    state, carriages, plant
        As :func:`plant_derivative` (``state`` without ``s``).
    lag : float
        How long before ``state`` the carriage values held (s).

    Returns
    -------
    tensions : list of float
        Cable tensions (N), 0 for a slack cable (not stretched, or its damper would push).
    lengths : list of float
        Cable lengths ``L_i`` (m), the carriages moved on by ``lag``.
    forces : list of float
        Horizontal cable force on each carriage, ``F_c = A_c T`` (N).
    detail : tuple
        For :func:`force_rates`.
    """
    details: list[CableDetail] = []
    ax, ay, angular, _ = _evaluate(state, [0.0] * len(plant.cables), lag, carriages, plant, details)
    forces = [0.0] * plant.n_carriages
    for tension, ux, _, _, k, sd, *_ in details:
        if k >= 0:
            forces[k] += (ux - sd) * tension      # A_c: the cable's pull on its carriage along the guide
    return [d[0] for d in details], [d[12] for d in details], forces, (details, ax, ay, angular)


def force_rates(detail: Detail, state: Sequence[float], tau: Sequence[float], carriages: Sequence[float],
                plant: SplitPlant) -> list[float]:
    """``dF_c/dt`` (N/s) of :func:`cable_state`'s forces along the present motion, the carriages
    accelerating at their ``a_c`` (held over the lag) and the motors under ``tau`` (N m)."""
    details, ax, ay, angular = detail
    n, n_c = len(plant.cables), plant.n_carriages
    omega, r = state[5], plant.drum_radius
    stiffness, damping = plant.axial_stiffness, plant.axial_damping
    rates = [0.0] * n_c
    for (tension, ux, uy, arm, k, sd, transverse, tangent, along, stretch, unstretched, stretch_rate, _), \
            (*_, j, b), t, alpha_rate in zip(details, plant.cables, tau, state[6 + n:6 + 2 * n]):
        if k < 0:
            continue
        entry = ux - sd
        # u_i turns at the transverse speed over the tangent length; the tension follows the stretch
        # and, through the damper, its rate, which takes the accelerations of both halves
        rate = -uy * transverse / tangent * tension
        if tension > 0.0:
            alpha_acc = (t - b * alpha_rate - r * tension) / j
            length_acc = (ux * ax + uy * ay + arm * angular - entry * carriages[2 * n_c + k]
                          + transverse * transverse / tangent - along * omega * omega)
            rate += entry * (stiffness / unstretched * (stretch_rate + stretch * r * alpha_rate / unstretched)
                             + damping * (length_acc + r * alpha_acc))
        rates[k] += rate
    return rates


def _phi(z: float) -> tuple[float, ...]:
    """``phi_1, phi_2, phi_3`` of ``z``: ``phi_k(z) = (e^z - sum_{j<k} z^j/j!) / z^k``, by their series
    near 0 where the closed forms cancel."""
    if abs(z) < 0.5:
        series = []
        for k in (1, 2, 3):
            term, total = 1.0 / math.factorial(k), 0.0
            for j in range(24):
                total += term
                term *= z / (j + k + 1)
            series.append(total)
        return tuple(series)
    e = math.expm1(z)
    return e / z, (e - z) / (z * z), (e - z - 0.5 * z * z) / z ** 3


def carriage_coefficients(h: float, mass: float, damping: float) -> tuple[float, ...]:
    """Coefficients of :func:`carriage_step` for a step ``h`` (s), ``m_c`` (kg) and ``b_c`` (N s/m)."""
    beta = damping / mass
    phi1, phi2, phi3 = _phi(-beta * h)
    return (1.0 - beta * h * phi1, h * phi1 / mass, h * h * phi2 / mass, h * phi1, h * h * phi2 / mass,
            h ** 3 * phi3 / mass, h, mass, beta)


def carriage_step(position: float, velocity: float, force: float, force_rate: float, coefficients: Sequence[float]
                  ) -> tuple[float, float, float]:
    """Advance one carriage, ``m_c x'' + b_c x' = F + F' s``, exactly over a step.

    Parameters
    ----------
    position, velocity : float
        At the step's start (m, m/s).
    force, force_rate : float
        Cable force (N) at the step's start and its rate (N/s): a first-order hold.
    coefficients : tuple
        From :func:`carriage_coefficients` for the step, mass and damping.

    Returns
    -------
    (position, velocity, acceleration) : tuple of float
        At the end of the step; the acceleration is the first-order hold's prediction there (m/s^2).
    """
    decay, v_force, v_rate, x_velocity, x_force, x_rate, h, mass, beta = coefficients
    v = velocity * decay + force * v_force + force_rate * v_rate
    x = position + velocity * x_velocity + force * x_force + force_rate * x_rate
    return x, v, (force + force_rate * h) / mass - beta * v
