"""Paper B's trajectory generator (Section 4.2): end-effector references through waypoints, the
carriage references that hold them statically, and the joint references of the inverse kinematics;
its path (a) for a point mass too (:func:`plan_point_mass_path`).

(a) Between consecutive waypoints the pose follows a fifth-order Bezier curve whose control points
are the two waypoints, each three times: ``Q*(t) = Q_k + (Q_{k+1} - Q_k) sigma(tau)`` with
``sigma = 10 tau^3 - 15 tau^4 + 6 tau^5``, ``tau`` the fraction of the segment's duration. Velocity and
acceleration are zero at every waypoint. :func:`plan_path` and :func:`path_reference` do this for
poses of any size: ``(x, y, delta)`` of a rigid body, ``(x, y)`` of a point mass.

(b)-(c) At every reference pose, ``T_1 = T_o*`` and the static equilibrium of the end-effector and the
carriages gives ``T_2, T_3, T_4`` and the carriage references ``x_c*`` (Newton's method,
:func:`cdpr.rigid_body.statics.static_equilibrium`; on more than four cables from fixed anchors, the tensions
nearest ``T_o*``).
A segment is a straight line in pose space, so its statics are functions of ``sigma`` alone: they are
solved once, at initialization, on a grid of ``sigma`` (each solve warm-started from the previous one)
and interpolated by not-a-knot cubic splines in ``sigma`` (:mod:`cdpr.trajectory_generation.cubic_spline`);
the time rates follow by the chain rule through ``d sigma/dt``.

On a point mass (:func:`plan_point_mass_path`) the joint references and tensions are exact at every
instant, not interpolated (:func:`cdpr.point_mass.references.joint_references`): the plan holds the path only,
checked at initialization against the tension bounds (the reference's force ``m (Q*'' - g)``).

(d) Joint references ``alpha* = (L_ref - l*) / r_w`` (eq. 8, positive winding in) with ``l*`` the
unstretched length that carries the static tension: ``L(q*) / (1 + T*/EA)`` for elastic cables (the
stretch is compensated), ``L(q*)`` for rigid ones. The encoder zero ``L_ref`` is a free cable length
of 0 for every cable, so the joint angles of the plant and of the generator agree whatever pose
either starts from (the paper zeroes them at the start pose, which differs by a constant).

:func:`reference` and :func:`accelerations` run at every step; their C twin is ``kernels.c`` beside this
module, and :mod:`cdpr.trajectory_generation` exports the one that runs.
"""
import bisect
from collections.abc import Sequence
from typing import NamedTuple

from cdpr.point_mass.errors import DomainError
from cdpr.point_mass.model import PointMassModel
from cdpr.point_mass.references import force_shortfall, joint_references
from cdpr.rigid_body.errors import StaticsError
from cdpr.rigid_body.geometry import joint_angles
from cdpr.rigid_body.model import RigidBodyModel, pretensioned_joint_angles
from cdpr.rigid_body.statics import Equilibrium, static_equilibrium
from cdpr.trajectory_generation.cubic_spline import Cubic, linspace, not_a_knot_spline
from cdpr.trajectory_generation.errors import WaypointError


class Segment(NamedTuple):
    """One Bezier segment: ``start`` time and ``duration`` (s), start ``pose`` and its change
    ``delta_pose`` (m, m, rad; m, m on a point mass), and per ``sigma`` interval, per quantity (carriage
    positions (m), static tensions (N), joint angles (rad)), the cubic's coefficients in ``sigma - sigma_j``,
    highest power first (none in a :class:`Path`)."""

    start: float
    duration: float
    pose: tuple[float, ...]
    delta_pose: tuple[float, ...]
    coefficients: Sequence[tuple[Cubic, ...]]


class Plan(NamedTuple):
    segments: list[Segment]
    starts: list[float]
    end_time: float
    n_carriages: int
    n_cables: int
    intervals: int


# reference(): pose, pose_rate, carriages, tensions, alpha, alpha_rate
References = tuple[list[float], list[float], list[float], list[float], list[float], list[float]]


class Path(NamedTuple):
    """The segments through the waypoints (:class:`Segment`, no coefficients), their start
    times (s) and the end of the last (s): a :class:`Plan` without statics."""

    segments: list[Segment]
    starts: list[float]
    end_time: float


def quintic_blend(tau: float) -> tuple[float, float]:
    """``sigma(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5`` and ``d sigma / d tau`` on ``[0, 1]``.

    The fifth-order Bezier polynomial with control values ``0, 0, 0, 1, 1, 1``: its first and second
    derivatives vanish at both ends.
    """
    tau2 = tau * tau
    return tau2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau)), 30.0 * tau2 * (1.0 + tau * (-2.0 + tau))


def _pose_text(pose: Sequence[float]) -> str:
    names, units = ("x", "y", "delta")[:len(pose)], ("m", "m", "rad")
    return f"({', '.join(names)}) = ({', '.join(f'{v:.6g} {u}' for v, u in zip(pose, units))})"


def path_point(segment: Segment, sigma: float) -> list[float]:
    """The pose ``Q_k + (Q_{k+1} - Q_k) sigma`` on ``segment`` (:class:`Segment`) at ``sigma``."""
    return [p + sigma * d for p, d in zip(segment.pose, segment.delta_pose)]


def _along(segment: Segment, factor: float) -> list[float]:
    """``(Q_{k+1} - Q_k) factor``: a rate (``factor`` = ``sigma'``) or an acceleration (``sigma''``)."""
    return [factor * d for d in segment.delta_pose]


def plan_path(waypoints: Sequence[Sequence[float]], durations: Sequence[float], start_time: float = 0.0) -> Path:
    """The straight segments through ``waypoints``, each run by the quintic blend.

    Parameters
    ----------
    waypoints : sequence of sequence of float
        At least two poses of one size: ``(x, y, delta)`` (m, m, rad) or ``(x, y)`` (m).
    durations : sequence of float
        Time of each segment (s), one fewer than the waypoints, each > 0.
    start_time : float
        When the first segment starts (s); the first pose is held before.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        Naming the durations' count or the first duration that is not > 0.
    """
    if len(waypoints) < 2 or len(durations) != len(waypoints) - 1:
        raise ValueError(f"{len(waypoints)} waypoints need {max(len(waypoints) - 1, 1)} durations, "
                         f"got {len(durations)}")
    for k, duration in enumerate(durations):
        if not duration > 0.0:
            raise ValueError(f"duration of segment {k + 1} (waypoint {k + 1} to {k + 2}) is {duration:g} s; "
                             f"it must be > 0")
    segments: list[Segment] = []
    start = start_time
    for pose0, pose1, duration in zip(waypoints, waypoints[1:], durations):
        segments.append(Segment(start, float(duration), tuple(pose0), tuple(b - a for a, b in zip(pose0, pose1)), ()))
        start += duration
    return Path(segments, [s.start for s in segments], start)


def _statics(pose: Sequence[float], model: RigidBodyModel, tension_fixed: float, elastic: bool,
             guess: Equilibrium | None) -> tuple[Equilibrium, list[float]]:
    """Carriage positions, tensions and joint angles of the static equilibrium at ``pose``."""
    equilibrium = static_equilibrium(pose, model, tension_fixed, guess)
    zeros = [0.0] * len(model.inertia)
    angles = (pretensioned_joint_angles(equilibrium.q, equilibrium.tensions, zeros, model) if elastic
              else joint_angles(equilibrium.q, zeros, model))
    return equilibrium, [*equilibrium.q[3:], *equilibrium.tensions, *angles]


def plan_trajectory(waypoints: Sequence[Sequence[float]], durations: Sequence[float], model: RigidBodyModel,
                    tension_fixed: float, elastic: bool = True, samples: int = 32, start_time: float = 0.0) -> Plan:
    """Precompute the references through ``waypoints`` (the statics of every ``sigma`` sample).

    Parameters
    ----------
    waypoints : sequence of (x, y, delta)
        At least two poses (m, m, rad).
    durations : sequence of float
        Time of each segment (s), one fewer than the waypoints, each > 0.
    model : cdpr.rigid_body.model.RigidBodyModel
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
    path = plan_path(waypoints, durations, start_time)
    if not (isinstance(samples, int) and samples >= 2):
        raise ValueError(f"samples = {samples!r}: at least 2 intervals per segment")
    for k, pose in enumerate(waypoints):
        try:
            _statics(pose, model, tension_fixed, elastic, None)
        except StaticsError as exc:
            raise WaypointError(f"waypoint {k + 1} {_pose_text(pose)} is outside the workspace: "
                                f"{str(exc).split(': ', 1)[1]}") from None
    sigmas = linspace(samples + 1)
    segments: list[Segment] = []
    guess: Equilibrium | None = None
    for k, segment in enumerate(path.segments):
        rows = []
        for sigma in sigmas:
            pose = path_point(segment, sigma)
            try:
                guess, row = _statics(pose, model, tension_fixed, elastic, guess)
            except StaticsError as exc:
                raise WaypointError(f"the path from waypoint {k + 1} to {k + 2} leaves the workspace at "
                                    f"sigma = {sigma:.4g}, {_pose_text(pose)}: "
                                    f"{str(exc).split(': ', 1)[1]}") from None
            rows.append(row)
        segments.append(segment._replace(coefficients=not_a_knot_spline(sigmas, rows)))
    return Plan(segments, path.starts, path.end_time, len(model.mass) - 3, len(model.inertia), samples)


def _blend(path: Path | Plan, t: float) -> tuple[Segment, float, float, float]:
    """The segment of ``path`` (:class:`Path` or :class:`Plan`) at time ``t`` (s), ``sigma``,
    ``d sigma/dt`` (1/s) and ``d2 sigma/dt2`` (1/s2)."""
    index = max(bisect.bisect_right(path.starts, t) - 1, 0)
    segment = path.segments[index]
    tau = (t - segment.start) / segment.duration
    if tau <= 0.0:
        return segment, 0.0, 0.0, 0.0
    if tau >= 1.0:
        return segment, 1.0, 0.0, 0.0
    sigma, slope = quintic_blend(tau)
    return (segment, sigma, slope / segment.duration,
            60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau)) / (segment.duration * segment.duration))


def path_reference(path: Path | Plan, t: float) -> tuple[list[float], list[float], list[float]]:
    """The pose reference at time ``t`` (s) on ``path`` (:class:`Path` or :class:`Plan`), exact.

    Returns
    -------
    pose, pose_rate, pose_acceleration : list of float
        ``Q* = Q_k + (Q_{k+1} - Q_k) sigma``, ``Q*' = (Q_{k+1} - Q_k) sigma'`` and
        ``Q*'' = (Q_{k+1} - Q_k) sigma''`` in the waypoints' units (m, m, rad), per s and per s2; the
        rate and the acceleration are zero at every waypoint.
    """
    segment, sigma, rate, acceleration = _blend(path, t)
    return path_point(segment, sigma), _along(segment, rate), _along(segment, acceleration)


def _unheld(reference: Sequence[float], model: PointMassModel, tension_min: float, tension_max: float) -> str | None:
    """Why no tensions within ``[tension_min, tension_max]`` (N) give the force ``m (X'' - g)`` that the
    point-mass reference ``(x, y, vx, vy, ax, ay)`` needs, or None when some do."""
    n = len(model.anchors_x)
    try:
        *_, tensions, saturated, _ = joint_references(reference, model, [tension_min] * n, [tension_max] * n)
    except DomainError as exc:
        return str(exc)
    if not saturated:
        return None
    (gx, gy), (ax, ay) = model.gravity, reference[4:]
    return (f"no tensions within [{tension_min:g}, {tension_max:g}] N give m (a - g) = "
            f"({model.mass * (ax - gx):.6g}, {model.mass * (ay - gy):.6g}) N there, short by "
            f"{force_shortfall(reference, tensions, model):.4g} N")


def plan_point_mass_path(waypoints: Sequence[Sequence[float]], durations: Sequence[float], model: PointMassModel,
                         tension_min: float, tension_max: float, samples: int = 32, start_time: float = 0.0) -> Path:
    """The path through the waypoints of a point mass, checked against the tension bounds.

    At every waypoint (at rest) and at ``samples`` instants of each segment's time, some tensions
    within the bounds must give the force the reference needs, ``S T = m (X*'' - g)``: the test of
    :func:`cdpr.point_mass.references.joint_references`, whose tensions the reference then carries.

    Parameters
    ----------
    waypoints : sequence of (x, y)
        At least two positions (m).
    durations : sequence of float
        Time of each segment (s), one fewer than the waypoints, each > 0.
    model : cdpr.point_mass.model.PointMassModel
        Its mass, anchors and gravity (the winches are not used).
    tension_min, tension_max : float
        Bounds of every cable's tension (N), ``tension_min < tension_max``.
    samples : int
        Intervals of each segment's time checked (>= 2).
    start_time : float
        When the first segment starts (s); the first position is held before.

    Returns
    -------
    Path

    Raises
    ------
    WaypointError
        Naming the first waypoint (1-based) outside the workspace and why, or the first instant of a
        path between two feasible waypoints where it leaves the workspace or runs too fast for the bounds.
    """
    path = plan_path(waypoints, durations, start_time)
    if not (isinstance(samples, int) and samples >= 2):
        raise ValueError(f"samples = {samples!r}: at least 2 intervals per segment")
    for k, position in enumerate(waypoints):
        reason = _unheld((*position, 0.0, 0.0, 0.0, 0.0), model, tension_min, tension_max)
        if reason:
            raise WaypointError(f"waypoint {k + 1} {_pose_text(position)} is outside the workspace: {reason}")
    for k, segment in enumerate(path.segments):
        for i in range(1, samples):
            t = segment.start + segment.duration * i / samples
            position, rate, acceleration = path_reference(path, t)
            reason = _unheld((*position, *rate, *acceleration), model, tension_min, tension_max)
            if reason is None:
                continue
            where = f"at t = {t:.6g} s (tau = {i / samples:.4g}), {_pose_text(position)}: {reason}"
            if _unheld((*position, 0.0, 0.0, 0.0, 0.0), model, tension_min, tension_max):
                raise WaypointError(f"the path from waypoint {k + 1} to {k + 2} leaves the workspace {where}")
            raise WaypointError(f"the path from waypoint {k + 1} to {k + 2} is too fast for the tension bounds "
                                f"{where}; at rest they hold it there: a longer duration of segment {k + 1} lowers "
                                f"the acceleration")
    return path


def _sample(plan: Plan, t: float) -> tuple[Segment, float, float, float, int, float]:
    """:func:`_blend` at time ``t`` (s), then the ``sigma`` interval ``j`` and ``u = sigma - sigma_j``."""
    segment, sigma, rate, acceleration = _blend(plan, t)
    n = plan.intervals
    j = min(int(sigma * n), n - 1)
    return segment, sigma, rate, acceleration, j, sigma - j / n


def reference(plan: Plan, t: float) -> References:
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
    return (path_point(segment, sigma), _along(segment, rate), values[:n_c], values[n_c:n_c + n_cables],
            values[n_c + n_cables:], slopes)


def accelerations(plan: Plan, t: float) -> tuple[list[float], list[float]]:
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
    return (_along(segment, acceleration),
            [acceleration * ((3.0 * c3 * u + 2.0 * c2) * u + c1) + rate * rate * (6.0 * c3 * u + 2.0 * c2)
             for c3, c2, c1, _ in segment.coefficients[j][plan.n_carriages + plan.n_cables:]])
