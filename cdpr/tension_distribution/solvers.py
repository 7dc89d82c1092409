"""The tension solvers of :mod:`cdpr.tension_distribution.analysis` on plain floats, for the controllers
inside the FMUs (which carry only the standard library): the same four methods, the same decisions, the
same tensions to rounding, for a structure matrix ``A`` of a few rows (2 or 3: the degrees of freedom) and
up to a few more columns (the cables)::

    A t = w,   t_min <= t <= t_max

``A``'s columns are the wrenches of unit tensions (the rows of ``-J_L^T``,
:func:`cdpr.rigid_body.geometry.structure_matrices`); the methods are the analysis' (see its docstring):
Pott's closed form, his improved closed form, the bounded minimum-2-norm tensions (``"qp"``, the one
algorithm of :mod:`cdpr.tension_distribution.minimum_norm`) and any tensions at all (``"lp"``). The
least-norm solves of the closed forms are :func:`cdpr.linear_algebra.least_norm`; the feasibility LP,
which the analysis hands to HiGHS, is a bounded-variable primal simplex here (:func:`_nearest_producible`),
on the same phase-1 problem.

Where the analysis returns no tensions, these functions return the best effort a controller can
apply, with ``solved`` False: the closed forms, their last tensions clipped to the bounds; ``"qp"`` and
``"lp"``, tensions within the bounds whose wrench misses ``w`` by the least 1-norm (the LP's).
"""
import math
from collections.abc import Sequence

from cdpr.linear_algebra import Matrix, dot, least_norm, solve
from cdpr.tension_distribution.minimum_norm import tension_distribution

METHODS = ("closed_form", "improved_closed_form", "qp", "lp")

Tolerances = tuple[float, float]     # slack on a tension, on a wrench
Solved = tuple[list[float], bool]    # the tensions and whether they solve A t = w


def solve_tensions(structure_matrix: Matrix, wrench: Sequence[float], t_min: Sequence[float], t_max: Sequence[float],
                   method: str = "qp") -> Solved:
    """Cable tensions ``t`` with ``A t = w`` and ``t_min <= t <= t_max``, by one of :data:`METHODS`.

    Parameters
    ----------
    structure_matrix : sequence of d sequences of n float
        Rows of ``A``, ``d < n``, of rank ``d`` (force x and y in N/N, the moment in N m/N for a planar
        rigid body). A matrix of lower rank (a singular pose) gives ``solved`` False from the closed
        forms unless the wrench happens to lie in its range.
    wrench : sequence of d float
        ``w``, the wrench the cables must produce (N, N m).
    t_min, t_max : sequence of n float
        Tension bounds per cable (N), ``t_min < t_max`` (not checked here: the caller checks its
        parameters once, this runs at every control step).
    method : str
        One of :data:`METHODS`.

    Returns
    -------
    tensions : list of n float
        Within the bounds; ``A t = w`` when ``solved``, else the best effort (module docstring).
    solved : bool
        As :func:`cdpr.tension_distribution.analysis.solve_tensions`' ``solved``: False from a closed form does not
        prove the wrench infeasible, False from ``"qp"`` or ``"lp"`` does.

    Raises
    ------
    ValueError
        On an unknown method.
    """
    if method not in _SOLVERS:
        raise ValueError(f"method {method!r} is not one of {', '.join(METHODS)}")
    return _SOLVERS[method](structure_matrix, list(wrench), t_min, t_max, _tolerances(structure_matrix, t_min, t_max))


def _tolerances(A: Matrix, t_min: Sequence[float], t_max: Sequence[float]) -> Tolerances:
    """Slack on a tension and on a wrench, as :func:`cdpr.tension_distribution.analysis._tolerances`."""
    tension = 1e-10 * max(1.0, max(abs(v) for v in t_min), max(abs(v) for v in t_max))
    return tension, tension * max(sum(abs(a) for a in row) for row in A)


def _clipped(t: Sequence[float], t_min: Sequence[float], t_max: Sequence[float]) -> list[float]:
    return [min(max(v, lo), hi) for v, lo, hi in zip(t, t_min, t_max)]


def _columns(A: Matrix, cables: Sequence[int]) -> list[list[float]]:
    return [[row[i] for i in cables] for row in A]


def _closed_form(A, w, t_min, t_max, tol, improve=False):
    """Pott's closed form; with ``improve``, his improved algorithm (hold the worst cable, solve again)."""
    tol_t, tol_w = tol
    t = [0.0] * len(t_min)
    free = list(range(len(t_min)))
    remaining = w                   # the wrench left to the free cables
    while True:
        columns = _columns(A, free)
        middle = [0.5 * (t_min[i] + t_max[i]) for i in free]
        deviation, _, _ = least_norm(columns, [r - dot(row, middle) for row, r in zip(columns, remaining)])
        for i, m, step in zip(free, middle, deviation):
            t[i] = m + step
        free_t = [t[i] for i in free]
        if max(abs(dot(row, free_t) - r) for row, r in zip(columns, remaining)) > tol_w:
            # the free columns do not span the wrenches: holding the last cable lost rank, or A lacks it
            return _clipped(t, t_min, t_max), False
        worst, excess, bound = None, -math.inf, None
        for i in free:
            over, under = t[i] - t_max[i], t_min[i] - t[i]
            if max(over, under) > excess:
                worst, excess, bound = i, max(over, under), (t_max[i] if over > under else t_min[i])
        if excess <= tol_t:
            return _clipped(t, t_min, t_max), True
        if not improve or len(free) == len(A):
            return _clipped(t, t_min, t_max), False
        t[worst] = bound
        free.remove(worst)
        remaining = [r - row[worst] * bound for row, r in zip(A, remaining)]


def _improved_closed_form(A: Matrix, w: Sequence[float], t_min: Sequence[float], t_max: Sequence[float],
                          tol: Tolerances) -> Solved:
    return _closed_form(A, w, t_min, t_max, tol, improve=True)


def _feasibility(A: Matrix, w: Sequence[float], t_min: Sequence[float], t_max: Sequence[float],
                 tol: Tolerances) -> Solved:
    tensions, missed = _nearest_producible(A, w, t_min, t_max)
    return tensions, missed <= tol[1]


def _minimum_norm(A: Matrix, w: Sequence[float], t_min: Sequence[float], t_max: Sequence[float],
                  tol: Tolerances) -> Solved:
    """The bounded minimum-2-norm tensions (:func:`cdpr.tension_distribution.minimum_norm.tension_distribution`);
    where it finds the wrench outside what the bounded tensions produce, the LP decides, and gives its
    best effort when it agrees."""
    tensions, saturated, _ = tension_distribution(A, w, t_min, t_max)
    if not saturated:
        return tensions, True
    return _feasibility(A, w, t_min, t_max, tol)


def _nearest_producible(A, w, t_min, t_max):
    """Tensions within the bounds whose wrench misses ``w`` by the least 1-norm, and that 1-norm.

    The phase-1 LP of :func:`cdpr.tension_distribution.analysis._feasibility`: minimise ``sum(e+ + e-)`` subject to
    ``A t + e+ - e- = w``, bounds on ``t``, ``e+, e- >= 0``. Bounded-variable primal simplex: every
    variable outside the basis sits on one of its bounds; it starts with every tension at ``t_min`` and
    the excess or shortfall of each row in the basis. Bland's rule (the first variable that improves
    enters, the first to block leaves) makes it finite on degenerate vertices.
    """
    d, n = len(A), len(t_min)
    size = n + 2 * d
    columns = [[row[j] for row in A] for j in range(n)]
    columns += [[sign if p == r else 0.0 for p in range(d)] for sign in (1.0, -1.0) for r in range(d)]
    cost = [0.0] * n + [1.0] * (2 * d)
    lower = list(t_min) + [0.0] * (2 * d)
    upper = list(t_max) + [math.inf] * (2 * d)
    x = list(lower)
    residual = [wr - dot(row, t_min) for row, wr in zip(A, w)]
    basis = [n + r if residual[r] >= 0.0 else n + d + r for r in range(d)]
    for _ in range(50 * size):
        matrix = [[columns[j][p] for j in basis] for p in range(d)]
        nonbasic = [j for j in range(size) if j not in basis]
        rest = [wr - sum(columns[j][p] * x[j] for j in nonbasic) for p, wr in enumerate(w)]
        for j, v in zip(basis, solve(matrix, rest)):
            x[j] = v
        y = solve([list(c) for c in zip(*matrix)], [cost[j] for j in basis])
        entering = None
        for j in nonbasic:
            reduced = cost[j] - dot(y, columns[j])
            slack = 1e-12 * (1.0 + sum(abs(a * b) for a, b in zip(y, columns[j])))
            if (x[j] == lower[j] and reduced < -slack) or (x[j] == upper[j] and reduced > slack):
                entering, sign = j, (1.0 if x[j] == lower[j] else -1.0)
                break
        if entering is None:
            return _clipped(x[:n], t_min, t_max), sum(x[n:])
        change = [-sign * g for g in solve(matrix, columns[entering])]
        limit, leaving, leaving_value = upper[entering] - lower[entering], None, None
        scale = 1e-12 * max(abs(c) for c in change)
        for r, (j, c) in enumerate(zip(basis, change)):
            if c < -scale:
                room, value = (x[j] - lower[j]) / -c, lower[j]
            elif c > scale and upper[j] < math.inf:
                room, value = (upper[j] - x[j]) / c, upper[j]
            else:
                continue
            if room < limit or (room == limit and leaving is not None and j < basis[leaving]):
                limit, leaving, leaving_value = room, r, value
        if leaving is None and limit == math.inf:
            raise RuntimeError(f"the simplex found an unbounded ray of a bounded problem (rounding) for "
                               f"A = {A}, w = {w}")
        if leaving is None:
            x[entering] = upper[entering] if sign > 0.0 else lower[entering]
        else:
            x[entering] += sign * limit
            x[basis[leaving]] = leaving_value
            basis[leaving] = entering
    raise RuntimeError(f"the simplex did not settle in {50 * size} iterations for A = {A}, w = {w}")


_SOLVERS = {
    "closed_form": _closed_form,
    "improved_closed_form": _improved_closed_form,
    "qp": _minimum_norm,
    "lp": _feasibility,
}
