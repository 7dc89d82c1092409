"""Paper B's trajectory generator (Section 4.2): end-effector references through waypoints, the
carriage references that hold them statically, and the joint references of the inverse kinematics.

(a) Between consecutive waypoints the pose follows a fifth-order Bezier curve whose control points
are the two waypoints, each three times: ``Q*(t) = Q_k + (Q_{k+1} - Q_k) sigma(tau)`` with
``sigma = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau`` the fraction of the segment's duration. Velocity and
acceleration are zero at every waypoint.

(b)-(c) At every reference pose, ``T_1 = T_o*`` and the static equilibrium of the end-effector and the
carriages gives ``T_2, T_3, T_4`` and the carriage references ``x_c*`` (Newton's method,
:func:`cdpr.statics.static_equilibrium`; on more than four cables from fixed anchors, the tensions
nearest ``T_o*``).
A segment is a straight line in pose space, so its statics are functions of ``sigma`` alone: they are
solved once, at initialization, on a grid of ``sigma`` (each solve warm-started from the previous one)
and interpolated by not-a-knot cubic splines in ``sigma`` (:mod:`cdpr.cubic_spline`); the time rates
follow by the chain rule through ``d sigma/dt``.

(d) Joint references ``alpha* = (L_ref - l*) / r_w`` (eq. 8, positive winding in) with ``l*`` the
unstretched length that carries the static tension: ``L(q*) / (1 + T*/EA)`` for elastic cables (the
stretch is compensated), ``L(q*)`` for rigid ones. The encoder zero ``L_ref`` is a free cable length
of 0 for every cable, so the joint angles of the plant and of the generator agree whatever pose
either starts from (the paper zeroes them at the start pose, which differs by a constant).
"""
import bisect
from collections import namedtuple

from cdpr.carriage import joint_angles, pretensioned_joint_angles
from cdpr.cubic_spline import linspace, not_a_knot_spline
from cdpr.errors import CDPRError
from cdpr.statics import StaticsError, static_equilibrium

Segment = namedtuple("Segment", "start duration pose delta_pose coefficients")
Segment.__doc__ = """One Bezier segment: ``start`` time and ``duration`` (s), start ``pose`` and its change
``delta_pose`` (m, m, rad), and per ``sigma`` interval, per quantity (carriage positions (m), static
tensions (N), joint angles (rad)), the cubic's coefficients in ``sigma - sigma_j``, highest power first."""

Plan = namedtuple("Plan", "segments starts end_time n_carriages n_cables intervals")


class WaypointError(CDPRError, ValueError):
    """A waypoint or a path between two is outside the workspace; the message names it and why."""


def quintic_blend(tau):
    """``sigma(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` and ``d sigma / d tau`` on ``[0, 1]``.

    The fifth-order Bezier polynomial with control values ``0, 0, 0, 1, 1, 1``: its first and second
    derivatives vanish at both ends.
    """
    tau2 = tau * tau
    return tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau)), 30.0 * tau2 * (1.0 + tau * (-2.0 + tau))


def _pose_text(pose):
    return f"(x, y, delta) = ({pose[0]:.6g} m, {pose[1]:.6g} m, {pose[2]:.6g} rad)"


def _statics(pose, model, tension_fixed, elastic, guess):
    """Carriage positions, tensions and joint angles of the static equilibrium at ``pose``."""
    equilibrium = static_equilibrium(pose, model, tension_fixed, guess)
    zeros = [0.0] * len(model.inertia)
    angles = (pretensioned_joint_angles(equilibrium.q, equilibrium.tensions, zeros, model) if elastic
              else joint_angles(equilibrium.q, zeros, model))
    return equilibrium, [*equilibrium.q[3:], *equilibrium.tensions, *angles]


def plan_trajectory(waypoints, durations, model, tension_fixed, elastic=True, samples=32, start_time=0.0):
    """Precompute the references through ``waypoints`` (the statics of every ``sigma`` sample).

    Parameters
    ----------
    waypoints : sequence of (x, y, delta)
        At least two poses (m, m, rad).
    durations : sequence of float
        Time of each segment (s), one fewer than the waypoints, each > 0.
    model : cdpr.carriage.CarriageModel
        The generator's model of the robot (with or without carriages).
    tension_fixed : float
        ``T_1 = T_o*`` (N).
    elastic : bool
        Compensate the cable stretch in the joint references (needs ``model.axial_stiffness``).
    samples : int
        ``sigma`` intervals per segment (>= 2).
    start_time : float
        When the first segment starts (s); the first pose is held before.

    Returns
    -------
    Plan

    Raises
    ------
    WaypointError
        Naming the first waypoint (1-based) outside the workspace and why, or the first point of a
        path between two feasible waypoints that leaves it.
    """
    if len(waypoints) < 2 or len(durations) != len(waypoints) - 1:
        raise ValueError(f"{len(waypoints)} waypoints need {max(len(waypoints) - 1, 1)} durations, "
                         f"got {len(durations)}")
    for k, duration in enumerate(durations):
        if not duration > 0.0:
            raise ValueError(f"duration of segment {k + 1} (waypoint {k + 1} to {k + 2}) is {duration:g} s; "
                             f"it must be > 0")
    if not (isinstance(samples, int) and samples >= 2):
        raise ValueError(f"samples = {samples!r}: at least 2 intervals per segment")
    for k, pose in enumerate(waypoints):
        try:
            _statics(pose, model, tension_fixed, elastic, None)
        except StaticsError as exc:
            raise WaypointError(f"waypoint {k + 1} {_pose_text(pose)} is outside the workspace: "
                                f"{str(exc).split(': ', 1)[1]}") from None
    sigmas = linspace(samples + 1)
    segments, start, guess = [], start_time, None
    for k, (pose0, pose1, duration) in enumerate(zip(waypoints, waypoints[1:], durations)):
        delta_pose = [b - a for a, b in zip(pose0, pose1)]
        rows = []
        for sigma in sigmas:
            pose = [a + sigma * d for a, d in zip(pose0, delta_pose)]
            try:
                guess, row = _statics(pose, model, tension_fixed, elastic, guess)
            except StaticsError as exc:
                raise WaypointError(f"the path from waypoint {k + 1} to {k + 2} leaves the workspace at "
                                    f"sigma = {sigma:.4g}, {_pose_text(pose)}: "
                                    f"{str(exc).split(': ', 1)[1]}") from None
            rows.append(row)
        segments.append(Segment(start, float(duration), tuple(pose0), tuple(delta_pose),
                                not_a_knot_spline(sigmas, rows)))
        start += duration
    return Plan(segments, [s.start for s in segments], start, len(model.mass) - 3, len(model.inertia), samples)


def _sample(plan, t):
    """The segment at time ``t`` (s), ``sigma``, ``d sigma/dt`` (1/s), ``d2 sigma/dt2`` (1/s2), the
    ``sigma`` interval ``j`` and ``u = sigma - sigma_j``."""
    index = max(bisect.bisect_right(plan.starts, t) - 1, 0)
    segment = plan.segments[index]
    tau = (t - segment.start) / segment.duration
    if tau <= 0.0:
        sigma, rate, acceleration = 0.0, 0.0, 0.0
    elif tau >= 1.0:
        sigma, rate, acceleration = 1.0, 0.0, 0.0
    else:
        sigma, slope = quintic_blend(tau)
        rate = slope / segment.duration
        acceleration = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)) / (segment.duration * segment.duration)
    n = plan.intervals
    j = min(int(sigma * n), n - 1)
    return segment, sigma, rate, acceleration, j, sigma - j / n


def reference(plan, t):
    """The references at time ``t`` (s).

    Returns
    -------
    pose, pose_rate : list of 3 float
        ``Q*`` (m, m, rad) and its rate (m/s, m/s, rad/s).
    carriages : list of float
        ``x_c*`` (m), one per carriage; empty without carriages.
    tensions : list of float
        Static tensions ``T*`` (N), ``T_1 = T_o*``.
    alpha, alpha_rate : list of float
        Joint references (rad) and their rates (rad/s).
    """
    segment, sigma, rate, _, j, u = _sample(plan, t)
    values = [((c3 * u + c2) * u + c1) * u + c0 for c3, c2, c1, c0 in segment.coefficients[j]]
    n_c, n_cables = plan.n_carriages, plan.n_cables
    slopes = [rate * ((3.0 * c3 * u + 2.0 * c2) * u + c1)
              for c3, c2, c1, _ in segment.coefficients[j][n_c + n_cables:]]
    pose = [p + sigma * d for p, d in zip(segment.pose, segment.delta_pose)]
    return (pose, [rate * d for d in segment.delta_pose], values[:n_c], values[n_c:n_c + n_cables],
            values[n_c + n_cables:], slopes)


def accelerations(plan, t):
    """The accelerations of the references at time ``t`` (s), zero at every waypoint (the quintic blend
    rests there).

    Returns
    -------
    pose_acceleration : list of 3 float
        ``Q*'' = (Q_{k+1} - Q_k) sigma''`` (m/s2, m/s2, rad/s2), exact (the segment is straight in pose).
    alpha_acceleration : list of float
        ``alpha*'' = alpha_sigma sigma'' + alpha_sigma_sigma sigma'^2`` (rad/s2) along the splines of
        :func:`reference`.
    """
    segment, _, rate, acceleration, j, u = _sample(plan, t)
    return ([acceleration * d for d in segment.delta_pose],
            [acceleration * ((3.0 * c3 * u + 2.0 * c2) * u + c1) + rate * rate * (6.0 * c3 * u + 2.0 * c2)
             for c3, c2, c1, _ in segment.coefficients[j][plan.n_carriages + plan.n_cables:]])
