"""Wrench-feasible workspace (paper B, Section 2.3, Figure 3): the poses at which cable tensions within
``[T_min, T_max]`` hold the end-effector, and for passive carriages the carriages too, at rest.

Fixed anchors (paper A's point mass, paper B's conventional scheme)
    A pose is wrench-feasible when some ``T`` within the bounds solves ``A T = -W``, ``A`` the structure
    matrix (paper A's ``S``, paper B's ``A_e^T``) and ``W`` the weight: a linear feasibility problem,
    decided exactly by :func:`cdpr.tension_distribution.analysis.solve_tensions` (``"lp"``).
Passive carriages (paper B's proposal)
    The carriage positions ``x_c`` are unknowns too: the pose is feasible when some ``x_c`` within the
    guides' travel and some ``T`` within the bounds satisfy all the rows of ``W - J_L(q)^T T = 0``, the
    end-effector's and each carriage's (:mod:`cdpr.rigid_body.statics`). ``x_c`` enters non-linearly, so no LP
    decides it. Each carriage carries two cables and feels no weight along its horizontal guide, so its
    balance ``a_i T_i + a_j T_j = 0`` fixes the ratio ``T_j / T_i = -a_i / a_j`` at each position: with
    it the carriage's two cables act on the end-effector as one wrench ``T_i g(x_c)``. Over a grid of
    both carriages' positions (:data:`CARRIAGE_GRID` per guide, at equal steps of the cable angle) the
    two magnitudes that come nearest to balancing the end-effector within the bounds follow from a
    bounded least squares in two unknowns, exact and vectorised. From the grid points nearest to
    balance, Newton's method on the full statics walks the curve of balanced configurations (5
    equations in 6 unknowns) to a point within every bound (:func:`_refined`); the pose is feasible
    when it balances to the tolerance of :func:`cdpr.rigid_body.statics.static_equilibrium`. A balanced
    configuration lies within half a grid cell of some grid point, whose residual is then below the
    largest difference between neighbouring grid points: where every residual exceeds twice that, the
    pose is declared infeasible without refining.

Everything takes and returns plain data (robots of :func:`cdpr.robot.load_robot`, lists
and floats); numpy and scipy inside, this is analysis, not the 1 ms loop.
"""
import math
from collections import namedtuple
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cdpr.point_mass import errors as point_mass_errors
from cdpr.point_mass.geometry import structure_matrix
from cdpr.point_mass.model import point_mass_model
from cdpr.rigid_body.errors import DomainError
from cdpr.rigid_body.geometry import length_hessians, length_jacobian, structure_matrices
from cdpr.rigid_body.model import RigidBodyModel, rigid_body_model
from cdpr.rigid_body.statics import net_force
from cdpr.robot import AnyRobot, PointMassRobot, RigidBodyRobot, Robot
from cdpr.tension_distribution.analysis import solve_tensions

CARRIAGE_GRID = 31   # carriage positions tried per guide before refining (5.3 deg steps of the cable angle)
GRID_ANGLE = 80.0    # deg, the largest cable angle from the vertical that the grid tries
SEEDS = 3            # grid points refined, nearest to balance first, before a pose is declared infeasible

Feasibility = namedtuple("Feasibility", "feasible q tensions residual")
Feasibility.__doc__ = """Whether a pose is wrench-feasible.

feasible : bool
q : tuple of float or None
    The generalized coordinates of the balance found (pose, then carriage positions; m, m, rad, m).
tensions : tuple of float or None
    Cable tensions (N) within the bounds that balance the robot at ``q``.
residual : float
    The 2-norm of the force/moment left unbalanced by the best tensions found (N and N m; 0 when
    ``feasible``, infinite when no configuration was even in the model's domain)."""


def workspace_bounds(robot: Robot) -> tuple[float, float, float, float]:
    """The rectangle ``(x_min, x_max, y_min, y_max)`` (m) swept for the end-effector's reference point:
    the frame of a rigid body (origin at the middle of its lower edge), the anchors' bounding box
    of a point mass."""
    if isinstance(robot, RigidBodyRobot):
        half = 0.5 * robot.frame.width
        return -half, half, 0.0, robot.frame.height
    xs, ys = zip(*robot.cables.anchors)
    return min(xs), max(xs), min(ys), max(ys)


def grid_axes(bounds: Sequence[float], resolution: float) -> tuple[list[float], list[float]]:
    """Cell centres along x and y (lists, m) of a grid of ``resolution`` (m) over ``bounds``.

    Each point stands for a ``resolution`` x ``resolution`` cell, so that the area of a set of points is
    their number times ``resolution ** 2``; the cells cover the rectangle up to less than one cell.
    """
    if not resolution > 0.0:
        raise ValueError(f"resolution {resolution:g} m must be > 0")
    x_min, x_max, y_min, y_max = bounds
    axes = []
    for low, high in ((x_min, x_max), (y_min, y_max)):
        count = math.floor((high - low) / resolution + 1e-9)
        if count < 1:
            raise ValueError(f"resolution {resolution:g} m is coarser than the workspace's extent "
                             f"{high - low:.6g} m")
        start = low + 0.5 * (high - low - (count - 1) * resolution)
        axes.append([start + k * resolution for k in range(count)])
    return axes[0], axes[1]


def wrench_feasible(robot: AnyRobot, pose: Sequence[float], tension_min: float, tension_max: float) -> Feasibility:
    """Decide whether tensions within ``[tension_min, tension_max]`` hold ``robot`` at rest at ``pose``.

    Parameters
    ----------
    robot : cdpr.robot.PointMassRobot or cdpr.robot.RigidBodyRobot
        From :func:`cdpr.robot.load_robot`.
    pose : sequence of float
        ``(x, y)`` (m) for a point mass, ``(x, y, delta)`` (m, m, rad) for a rigid body.
    tension_min, tension_max : float
        Tension bounds (N), ``tension_min < tension_max``.

    Returns
    -------
    Feasibility
    """
    return _feasibility_function(robot, tension_min, tension_max)(pose)


def wrench_feasible_grid(robot: AnyRobot, xs: Sequence[float], ys: Sequence[float], tension_min: float,
                         tension_max: float, orientation: float = 0.0) -> list[list[bool]]:
    """Wrench-feasibility of every point of a grid.

    Parameters
    ----------
    robot : cdpr.robot.PointMassRobot or cdpr.robot.RigidBodyRobot
        From :func:`cdpr.robot.load_robot`.
    xs, ys : sequence of float
        Grid coordinates of the end-effector's reference point (m).
    tension_min, tension_max : float
        Tension bounds (N).
    orientation : float
        End-effector orientation delta (rad) of a rigid body; must be 0 for a point mass.

    Returns
    -------
    list of list of bool
        ``feasible[j][i]`` for the point ``(xs[i], ys[j])``. A rigid end-effector whose corners leave the
        frame is not feasible there.
    """
    rigid = isinstance(robot, RigidBodyRobot)
    if not rigid and orientation != 0.0:
        raise ValueError(f"orientation {orientation} rad given for robot {robot.name!r}, a point "
                         f"mass, which has none")
    decide = _feasibility_function(robot, tension_min, tension_max)
    inside = inside_frame(robot, orientation)
    return [[inside(x, y) and decide((x, y, orientation) if rigid else (x, y)).feasible
             for x in xs] for y in ys]


def workspace_area(feasible: Sequence[Sequence[bool]], resolution: float) -> float:
    """Area (m^2) of the feasible points of a grid of ``resolution`` (m): count times cell area."""
    return sum(map(sum, feasible)) * resolution * resolution


def _checked_bounds(tension_min: float, tension_max: float) -> tuple[float, float]:
    if not (math.isfinite(tension_min) and math.isfinite(tension_max)):
        raise ValueError(f"tension bounds [{tension_min}, {tension_max}] N must be finite")
    if not tension_min < tension_max:
        raise ValueError(f"tension_min = {tension_min} N must be below tension_max = {tension_max} N")
    return float(tension_min), float(tension_max)


def _feasibility_function(robot: AnyRobot, tension_min: float, tension_max: float
                          ) -> Callable[[Sequence[float]], Feasibility]:
    """``pose -> Feasibility`` for ``robot`` and the bounds, with the model built once."""
    tension_min, tension_max = _checked_bounds(tension_min, tension_max)
    if isinstance(robot, PointMassRobot):
        model = point_mass_model(robot)
        weight = np.asarray(robot.gravity) * robot.end_effector.mass

        def point_mass(pose: Sequence[float]) -> Feasibility:
            try:
                ux, uy, _ = structure_matrix(pose[0], pose[1], model.anchors_x, model.anchors_y)
            except point_mass_errors.DomainError:
                return Feasibility(False, None, None, math.inf)
            return _linear(tuple(pose), [ux, uy], -weight, tension_min, tension_max)
        return point_mass

    rigid_model = rigid_body_model(robot)
    if not rigid_model.travel:
        def conventional(pose: Sequence[float]) -> Feasibility:
            try:
                structure, _ = structure_matrices(pose, rigid_model)
            except DomainError:
                return Feasibility(False, None, None, math.inf)
            return _linear(tuple(pose), structure, -np.asarray(rigid_model.gravity), tension_min, tension_max)
        return conventional
    pairs = _carriage_pairs(rigid_model)
    return lambda pose: _carriage_feasible(pose, rigid_model, pairs, tension_min, tension_max)


def _linear(q: tuple[float, ...], structure: ArrayLike, wrench: ArrayLike, tension_min: float,
            tension_max: float) -> Feasibility:
    try:
        found = solve_tensions(structure, wrench, tension_min, tension_max, method="lp")
    except ValueError:                  # a singular pose: the cables cannot balance every wrench
        return Feasibility(False, None, None, math.inf)
    tensions = tuple(found.tensions.tolist()) if found.solved else None
    return Feasibility(found.solved, q if found.solved else None, tensions, found.excess)


def _carriage_pairs(model: RigidBodyModel) -> list[tuple[int, ...]]:
    """The two cables ``(i, j)`` of each carriage, in carriage order; refuses what the search cannot do."""
    pairs = []
    for k in range(len(model.travel)):
        cables = [i for i, c in enumerate(model.coordinate) if c == 3 + k]
        if len(cables) != 2:
            raise ValueError(f"carriage {k + 1} carries {len(cables)} cables: the passive-carriage "
                             f"workspace is implemented for two per carriage (paper B's design)")
        pairs.append(tuple(cables))
    if len(pairs) != 2 or -1 in model.coordinate:
        raise ValueError("the passive-carriage workspace is implemented for two carriages carrying "
                         "every cable (paper B's design)")
    if any(model.gravity[3:]):
        raise ValueError(f"weight {model.gravity[3:]} N along the carriage guides: the search assumes "
                         f"horizontal guides in a vertical plane")
    return pairs


def inside_frame(robot: AnyRobot, orientation: float) -> Callable[[float, float], bool]:
    """``(x, y) -> bool``: every corner of a rigid end-effector within the frame (always True for a point)."""
    if isinstance(robot, PointMassRobot):
        return lambda x, y: True
    x_min, x_max, y_min, y_max = workspace_bounds(robot)
    c, s = math.cos(orientation), math.sin(orientation)
    hw, hh = 0.5 * robot.end_effector.width, 0.5 * robot.end_effector.height
    reach_x = abs(c) * hw + abs(s) * hh      # the rotated rectangle's half extents
    reach_y = abs(s) * hw + abs(c) * hh
    return lambda x, y: x_min < x - reach_x and x + reach_x < x_max and y_min < y - reach_y and y + reach_y < y_max


def _carriage_wrenches(pose: tuple[float, ...], model: RigidBodyModel, pairs: list[tuple[int, ...]], tension_min: float,
                       tension_max: float) -> tuple[list[NDArray[np.float64]], NDArray[np.float64], NDArray[np.float64],
                                                    NDArray[np.float64], NDArray[np.float64]]:
    """Per carriage, over :data:`CARRIAGE_GRID` positions within its travel: the positions, the tension ratio
    ``rho`` of its second cable to its first, the end-effector wrench ``g`` of a unit tension in the
    first (with the second at ``rho``), and the interval of that first tension that keeps both within
    the bounds (NaN where the carriage cannot balance with positive tensions or the geometry fails)."""
    # positions at equal steps of the cable angle from under (or over) the end-effector, within the
    # travel: short cables (the end-effector near a guide) turn fast as the carriage moves, long ones slowly
    angles = np.tan(np.radians(np.linspace(-GRID_ANGLE, GRID_ANGLE, CARRIAGE_GRID)))
    grids = [np.clip(pose[0] + max(abs(pose[1] - y), 1e-3) * angles, low, high)
             for y, (low, high) in zip(_guide_heights(model, pairs), model.travel)]
    n_grid = CARRIAGE_GRID
    rho = np.full((2, n_grid), np.nan)
    wrench = np.full((2, n_grid, 3), np.nan)
    for p in range(n_grid):
        try:
            end_effector, carriage_rows = structure_matrices((*pose, grids[0][p], grids[1][p]), model)
        except DomainError:
            continue
        columns = np.asarray(end_effector).T
        for k, (i, j) in enumerate(pairs):
            a_i, a_j = carriage_rows[k][i], carriage_rows[k][j]
            ratio = -a_i / a_j if a_j != 0.0 else -math.inf
            if ratio > 0.0:
                rho[k, p] = ratio
                wrench[k, p] = columns[i] + ratio * columns[j]
    with np.errstate(invalid="ignore", divide="ignore"):
        low = np.maximum(tension_min, tension_min / rho)
        high = np.minimum(tension_max, tension_max / rho)
    empty = ~(low <= high)
    low[empty] = high[empty] = np.nan
    return grids, rho, wrench, low, high


def _guide_heights(model: RigidBodyModel, pairs: list[tuple[int, ...]]) -> list[float]:
    """Height (m) of each carriage's guide, as the mean of its two pulley centres."""
    return [0.5 * (model.pulley_y[i] + model.pulley_y[j]) for i, j in pairs]


def _box_least_squares(g0: NDArray[np.float64], g1: NDArray[np.float64], w: NDArray[np.float64],
                       box: tuple[tuple[NDArray[np.float64], NDArray[np.float64]],
                                  tuple[NDArray[np.float64], NDArray[np.float64]]]
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``min |t0 g0 + t1 g1 - w|`` over ``t`` in a box, for arrays of problems (broadcast over the
    leading axes; the last axis of ``g0, g1, w`` holds the 3 wrench components).

    The objective is a convex quadratic in two unknowns: its minimum is the unconstrained one when that
    lies in the box, else on an edge, where it is the clipped minimum along the edge. Returns the
    residual norm and ``t0, t1``.
    """
    (low0, high0), (low1, high1) = box
    g00, g01, g11 = (g0 * g0).sum(-1), (g0 * g1).sum(-1), (g1 * g1).sum(-1)
    b0, b1 = (g0 * w).sum(-1), (g1 * w).sum(-1)
    det = g00 * g11 - g01 * g01
    best = np.full(np.broadcast(g00, low0, low1).shape, np.inf)
    t0 = np.full_like(best, np.nan)
    t1 = np.full_like(best, np.nan)
    # NaN (a carriage position that cannot balance, a singular pair) fails every comparison below
    with np.errstate(invalid="ignore", divide="ignore"):
        candidates = [((g11 * b0 - g01 * b1) / det, (g00 * b1 - g01 * b0) / det)]
        for bound0 in (low0, high0):
            candidates.append((bound0, np.clip((b1 - g01 * bound0) / g11, low1, high1)))
        for bound1 in (low1, high1):
            candidates.append((np.clip((b0 - g01 * bound1) / g00, low0, high0), bound1))
        for c0, c1 in candidates:
            inside = (c0 >= low0) & (c0 <= high0) & (c1 >= low1) & (c1 <= high1)
            residual = np.linalg.norm(c0[..., None] * g0 + c1[..., None] * g1 - w, axis=-1)
            better = inside & (residual < best)
            best = np.where(better, residual, best)
            t0 = np.where(better, c0, t0)
            t1 = np.where(better, c1, t1)
    return best, t0, t1


def _carriage_feasible(pose: Sequence[float], model: RigidBodyModel, pairs: list[tuple[int, ...]], tension_min: float,
                       tension_max: float) -> Feasibility:
    pose = tuple(float(v) for v in pose)
    grids, rho, wrench, low, high = _carriage_wrenches(pose, model, pairs, tension_min, tension_max)
    weight = -np.asarray(model.gravity[:3])
    residual, t0, t1 = _box_least_squares(
        wrench[0][:, None, :], wrench[1][None, :, :], weight,
        ((low[0][:, None], high[0][:, None]), (low[1][None, :], high[1][None, :])))
    finite = np.isfinite(residual)
    if not finite.any():
        return Feasibility(False, None, None, math.inf)
    # how much the residual varies between neighbouring grid points (see the module docstring)
    with np.errstate(invalid="ignore"):     # inf - inf where neither neighbour can balance
        steps = [np.abs(np.diff(residual, axis=a)) for a in (0, 1)]
    variation = max(float(np.max(s[np.isfinite(s)], initial=0.0)) for s in steps)
    order = np.argsort(residual, axis=None)[:SEEDS]
    n = len(model.coordinate)
    lower = np.array([tension_min] * n + [low for low, _ in model.travel])
    upper = np.array([tension_max] * n + [high for _, high in model.travel])
    for flat in order:
        if not residual.flat[flat] <= 2.0 * variation:
            break
        p0, p1 = np.unravel_index(flat, residual.shape)
        start = np.empty(n + 2)
        (i0, j0), (i1, j1) = pairs
        start[[i0, j0]] = t0[p0, p1] * np.array([1.0, rho[0, p0]])
        start[[i1, j1]] = t1[p0, p1] * np.array([1.0, rho[1, p1]])
        start[-2:] = grids[0][p0], grids[1][p1]
        found = _refined(pose, model, start, lower, upper)
        if found.feasible:
            return found
    return Feasibility(False, None, None, float(residual.flat[order[0]]))


def _refined(pose: tuple[float, ...], model: RigidBodyModel, start: NDArray[np.float64], lower: NDArray[np.float64],
             upper: NDArray[np.float64]) -> Feasibility:
    """Walk the balanced configurations from a grid point to one within the bounds.

    ``start``, ``lower`` and ``upper`` hold ``z = (T_1..T_n, x_c...)``. The balanced configurations at
    a pose form a curve (5 equations in 6 unknowns), so holding one unknown fixes a point of it, found
    by Newton's method from the last one. First ``T_1`` is held at the grid's value; while the point
    found leaves a bound, the unknown furthest outside (relative to its range) is held at that bound
    instead, which moves the point along the curve until it meets the bound. An unknown pushed out
    again after it was held means two bounds that the curve cannot meet together.
    """
    n = len(model.coordinate)
    tolerance = 1e-9 * (np.linalg.norm(model.gravity) + upper[0])   # that of cdpr.rigid_body.statics
    width = upper - lower
    z, held, pushed = np.array(start, dtype=float), 0, set()
    for _ in range(len(z)):
        z, residual = _balance(pose, model, z, held, tolerance)
        if not residual <= tolerance:
            break
        excess = np.maximum(lower - z, z - upper) / width
        worst = int(np.argmax(excess))
        if excess[worst] <= 1e-12:
            return Feasibility(True, (*pose, *z[n:].tolist()), tuple(z[:n].tolist()), residual)
        if worst in pushed:
            break
        pushed.add(worst)
        held = worst
        z[held] = np.clip(z[held], lower[held], upper[held])
    return Feasibility(False, None, None, math.inf)


def _balance(pose: tuple[float, ...], model: RigidBodyModel, z: NDArray[np.float64], held: int, tolerance: float,
             iterations: int = 30) -> tuple[NDArray[np.float64], float]:
    """Newton's method with backtracking on ``W - J_L(q)^T T = 0`` for every unknown of ``z`` but
    ``z[held]``; returns ``z`` and the residual norm (N, N m; infinite outside the model's domain)."""
    n = len(model.coordinate)
    free = [p for p in range(len(z)) if p != held]

    def unbalanced(z: NDArray[np.float64]) -> NDArray[np.float64]:
        try:
            return np.array(net_force((*pose, *z[n:]), z[:n], model))
        except DomainError:
            return np.full(len(z) - 1, np.inf)

    force = unbalanced(z)
    norm = float(np.linalg.norm(force))
    for _ in range(iterations):
        if not norm > tolerance:
            break
        q = (*pose, *z[n:])
        jacobian = -np.hstack((np.asarray(length_jacobian(q, model)).T,
                               np.tensordot(z[:n], np.asarray(length_hessians(q, model))[:, :, 3:], axes=1)))
        try:
            step = np.linalg.solve(jacobian[:, free], -force)
        except np.linalg.LinAlgError:
            break
        fraction = 1.0
        while fraction > 1e-4:
            trial = z.copy()
            trial[free] += fraction * step
            trial_force = unbalanced(trial)
            trial_norm = float(np.linalg.norm(trial_force))
            if trial_norm < (1.0 - 1e-4 * fraction) * norm:
                z, force, norm = trial, trial_force, trial_norm
                break
            fraction *= 0.5
        else:
            break
    return z, norm
