"""The bounded minimum-norm tension distribution on plain floats: for a structure matrix ``A`` of a few
rows (the degrees of freedom of a planar robot, 1 to 3) and more columns (the cables),

    minimise ||f||^2  subject to  A f = w,  lo <= f <= hi,

which is ``A^+ w`` whenever that lies inside the bounds. Paper A distributes its virtual force ``F_V``
over the four motor torques so ("pseudo-inverse with the constraint of only positive tensions").

The problem is a strictly convex QP, so its solution is the unique point satisfying the KKT
conditions; it is found exactly by testing the KKT conditions on active sets (cables held at a
bound): the previous call's set first (along a trajectory the set rarely changes, so one small solve
usually settles it), then the sets a damped Newton ascent of the dual walks through from there (the
set of the multipliers ``nu`` holds the cables whose ``(A^T nu)_i`` leaves their bounds: a few small
solves), and should that not settle, every set, fewest bounds first, once the zonotope's facets show
that some bounded forces give ``w``. Where the KKT conditions hold with a margin the active set is
unique, so the order only decides between sets that meet them within rounding, and the forces are
those of the set found, however it was found.

When no ``f`` within the bounds produces ``w`` (the wrench lies outside the zonotope ``A [lo, hi]``),
the best effort is the bounded least-squares solution ``min ||A f - w||`` (the nearest producible
wrench), reported as saturated: it lies on one of the zonotope's facets that face ``w`` (``rows - 1``
cables free, the rest at the bounds that push furthest out).

This is the library's one bounded minimum-norm algorithm: paper A's controllers and trajectories
distribute a point mass's force with it (2 rows; its C twin ``minimum_norm.c`` inside the point-mass
kernels), the rigid body's ``"qp"`` tension solver its wrench (3 rows,
:mod:`cdpr.tension_distribution.solvers`), and the analysis' ``"qp"``
(:mod:`cdpr.tension_distribution.analysis`) calls it too. Written on plain floats for the 1 ms loop.
"""
from collections.abc import Sequence
from functools import cache
from itertools import combinations, product

from cdpr.tension_distribution.layout import (
    ASCENT_HALVINGS,
    ASCENT_STEPS,
    DEGENERATE,
    FREE,
    LOWER,
    MAX_ROWS,
    TOLERANCE,
    UPPER,
)


@cache
def active_sets(n: int, rows: int = 2) -> tuple[tuple[int, ...], ...]:
    """Every assignment of (free, lower, upper) to ``n`` cables with at least ``rows`` free, fewest bounds
    first: the active sets :func:`tension_distribution` tries."""
    sets = []
    for n_bound in range(n - rows + 1):
        for bound in combinations(range(n), n_bound):
            for sides in product((LOWER, UPPER), repeat=n_bound):
                pattern = [FREE] * n
                for i, side in zip(bound, sides):
                    pattern[i] = side
                sets.append(tuple(pattern))
    return tuple(sets)


def tension_distribution(structure: Sequence[Sequence[float]], wrench: Sequence[float], lo: Sequence[float],
                         hi: Sequence[float], hint: tuple[int, ...] | None = None
                         ) -> tuple[list[float], bool, tuple[int, ...]]:
    """Bounded minimum-norm forces ``f`` with ``A f = w``.

    Parameters
    ----------
    structure : sequence of rows sequences of n float
        Rows of ``A`` (1 to 3 rows, fewer than the n columns): column ``i`` is the wrench of a unit
        force in cable ``i`` (point mass: ``u_i``; rigid body: ``(-u_i, -(R b_i) x u_i)``).
    wrench : sequence of rows float
        ``w``, in the units of ``A f``.
    lo, hi : sequence of n float
        Bounds per cable, ``lo_i < hi_i``.
    hint : tuple, optional
        The active set returned by the previous call, tried first.

    Returns
    -------
    forces : list of float
        Within ``[lo, hi]``; exactly ``A f = w`` unless saturated.
    saturated : bool
        True when no bounded ``f`` produces ``w``; ``forces`` then minimise ``||A f - w||``.
    active_set : tuple
        The active set of this solution (``0`` free, ``-1`` at lower, ``1`` at upper; when saturated,
        that of the zonotope facet holding the nearest wrench): pass it back as ``hint`` at the next call.

    Raises
    ------
    ValueError
        On a structure matrix of more than 3 rows.
    """
    rows = len(structure)
    if not 1 <= rows <= MAX_ROWS:
        raise ValueError(f"a structure matrix of {rows} rows: the distribution takes 1 to {MAX_ROWS} (a planar robot)")
    columns = list(zip(*structure))
    tol = TOLERANCE * (1.0 + max(abs(v) for v in hi) + max(abs(v) for v in lo))
    if hint is not None and hint.count(FREE) >= rows:
        forces = _kkt_solution(hint, columns, wrench, lo, hi, tol)
        if forces is not None:
            return forces, False, hint
    elif hint is not None:
        forces, residual = _face_solution(hint, columns, wrench, lo, hi)
        slack = 1.0
        for v in wrench:
            slack += abs(v)
        if _least_squares_optimal(forces, residual, columns, lo, hi, tol * slack):
            return forces, True, hint
    start = hint if hint is not None and hint.count(FREE) >= rows else (FREE,) * len(columns)
    found = _dual_ascent(start, columns, wrench, lo, hi, tol)
    if found is not None:
        return found[0], False, found[1]
    violated = _violated_faces(columns, wrench, lo, hi, tol)
    if not violated:
        for pattern in active_sets(len(columns), rows):
            forces = _kkt_solution(pattern, columns, wrench, lo, hi, tol)
            if forces is not None:
                return forces, False, pattern
        violated = _faces(columns)          # degenerate geometry: search every facet
    forces, pattern = _nearest_producible(columns, wrench, lo, hi, violated)
    return forces, True, pattern


def _dot(a, b):
    """``sum(a_k b_k)`` from the first product on, the order the C twin sums in."""
    total = a[0] * b[0]
    for k in range(1, len(a)):
        total += a[k] * b[k]
    return total


def _solve(gram, rhs):
    """``G^-1 r`` by Cramer's rule for the symmetric Gram matrix ``G`` (upper triangle used) of 1 to 3
    rows, or None where its determinant is below :data:`DEGENERATE` of ``trace^rows``."""
    rows = len(rhs)
    trace = gram[0][0]
    for k in range(1, rows):
        trace += gram[k][k]
    scale = trace
    for _ in range(1, rows):
        scale *= trace
    if rows == 1:
        det = gram[0][0]
        if det <= DEGENERATE * scale:
            return None
        return [rhs[0] / det]
    if rows == 2:
        (s11, s12), (_, s22) = gram
        det = s11 * s22 - s12 * s12
        if det <= DEGENERATE * scale:
            return None
        r1, r2 = rhs
        return [(s22 * r1 - s12 * r2) / det, (s11 * r2 - s12 * r1) / det]
    (s11, s12, s13), (_, s22, s23), (_, _, s33) = gram
    c11, c12, c13 = s22 * s33 - s23 * s23, s13 * s23 - s12 * s33, s12 * s23 - s13 * s22
    c22, c23, c33 = s11 * s33 - s13 * s13, s12 * s13 - s11 * s23, s11 * s22 - s12 * s12
    det = s11 * c11 + s12 * c12 + s13 * c13
    if det <= DEGENERATE * scale:
        return None
    r1, r2, r3 = rhs
    return [(c11 * r1 + c12 * r2 + c13 * r3) / det, (c12 * r1 + c22 * r2 + c23 * r3) / det,
            (c13 * r1 + c23 * r2 + c33 * r3) / det]


def _held_residual(pattern, columns, wrench, lo, hi):
    """``w`` less what the cables held at their bounds produce."""
    residual = list(wrench)
    for p, u, low, high in zip(pattern, columns, lo, hi):
        if p != FREE:
            bound = low if p == LOWER else high
            for k in range(len(residual)):
                residual[k] -= u[k] * bound
    return residual


def _multipliers(pattern, columns, wrench, lo, hi):
    """``nu`` with ``A_F A_F^T nu = w - A_H t_H``: the free cables ``F`` at ``A_F^T nu`` produce what the
    held ones ``H`` at their bounds leave of ``w``; None where the free columns do not span the rows."""
    rows = len(wrench)
    gram = [[0.0] * rows for _ in range(rows)]
    for p, u in zip(pattern, columns):
        if p == FREE:
            for a in range(rows):
                row, ua = gram[a], u[a]
                for b in range(a, rows):
                    row[b] += ua * u[b]
    return _solve(gram, _held_residual(pattern, columns, wrench, lo, hi))


def _projections(pattern, columns, wrench, lo, hi):
    """``(A^T nu)_i`` per cable (:func:`_multipliers`): the unconstrained optimum of each, or None."""
    nu = _multipliers(pattern, columns, wrench, lo, hi)
    return None if nu is None else [_dot(u, nu) for u in columns]


def _kkt_solution(pattern, columns, wrench, lo, hi, tol, projections=None):
    """The minimum-norm solution with ``pattern``'s cables at their bounds, or None if not optimal
    (``projections``: :func:`_projections` of ``pattern``, when the caller has them)."""
    if projections is None:
        projections = _projections(pattern, columns, wrench, lo, hi)
        if projections is None:
            return None
    forces = []
    for p, projected, low, high in zip(pattern, projections, lo, hi):
        if p == FREE:
            if projected < low - tol or projected > high + tol:
                return None
            forces.append(min(max(projected, low), high))
        elif p == LOWER:
            if projected > low + tol:        # the bound would not be pushing: not optimal
                return None
            forces.append(low)
        else:
            if projected < high - tol:
                return None
            forces.append(high)
    return forces


def _pattern_of(nu, columns, lo, hi):
    """The active set of the multipliers ``nu``: each cable held at the bound ``(A^T nu)_i`` crosses, but
    for the least far across, kept free so that ``rows`` are (fewer cannot produce every wrench)."""
    along = [_dot(u, nu) for u in columns]
    pattern = [LOWER if v < low else UPPER if v > high else FREE for v, low, high in zip(along, lo, hi)]
    short = len(nu) - pattern.count(FREE)
    if short > 0:
        held = sorted((max(low - v, v - high), i) for i, (v, low, high, p) in enumerate(zip(along, lo, hi, pattern))
                      if p != FREE)
        for _, i in held[:short]:
            pattern[i] = FREE
    return tuple(pattern)


def _dual(nu, columns, wrench, lo, hi):
    """The dual function ``w . nu - sum_i (s_i c_i - c_i^2 / 2)``, ``s = A^T nu``, ``c_i`` the clipped
    ``s_i``: concave, the most ``nu . (w - A t) + ||t||^2 / 2`` gives up over the bounded ``t``."""
    total = _dot(wrench, nu)
    for u, low, high in zip(columns, lo, hi):
        along = _dot(u, nu)
        clipped = min(max(along, low), high)
        total -= along * clipped - 0.5 * clipped * clipped
    return total


def _dual_ascent(pattern, columns, wrench, lo, hi, tol):
    """From ``pattern``'s multipliers, Newton's method on the dual, each step halved until it raises it:
    the step leads to the multipliers of the current active set (:func:`_pattern_of`, :func:`_multipliers`),
    and once that set meets the KKT conditions its forces are the answer. ``(forces, active set)``, or
    None where an active set loses rank, a step raises the dual by no fraction or leads back to its set
    (no bounded forces give ``w``, whose dual grows without bound, or that set was kept free to keep its
    rank), or the ascent does not settle in :data:`ASCENT_STEPS` steps."""
    nu = _multipliers(pattern, columns, wrench, lo, hi)
    if nu is None:
        nu = [0.0] * len(wrench)
    stepped = None                      # the active set a whole step was taken from
    for _ in range(ASCENT_STEPS):
        pattern = _pattern_of(nu, columns, lo, hi)
        if pattern == stepped:          # a whole step led back to its set: the ascent stands still there
            return None
        target = _multipliers(pattern, columns, wrench, lo, hi)
        if target is None:
            return None
        forces = _kkt_solution(pattern, columns, wrench, lo, hi, tol, [_dot(u, target) for u in columns])
        if forces is not None:
            return forces, pattern
        start, fraction = _dual(nu, columns, wrench, lo, hi), 1.0
        for _ in range(ASCENT_HALVINGS):
            trial = [a + fraction * (b - a) for a, b in zip(nu, target)]
            if _dual(trial, columns, wrench, lo, hi) > start:
                break
            fraction *= 0.5
        else:
            return None
        nu, stepped = trial, pattern if fraction == 1.0 else None
    return None


def _facets(columns):
    """``(free cables, outward normal)`` of every facet of the zonotope ``A [lo, hi]``: each ``rows - 1``
    columns span one, with a normal orthogonal to them on either side."""
    rows = len(columns[0])
    for free in combinations(range(len(columns)), rows - 1):
        if rows == 1:
            normal = (1.0,)
        elif rows == 2:
            (ux, uy), = (columns[j] for j in free)
            normal = (-uy, ux)
        else:
            (ax, ay, az), (bx, by, bz) = (columns[j] for j in free)
            normal = (ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx)
        yield free, normal
        yield free, tuple(-v for v in normal)


def _face_pattern(columns, free, normal):
    """Active set of the facet with outward ``normal``: ``free`` free, the others at the bound that pushes
    furthest along ``normal``."""
    return tuple(FREE if i in free else (UPPER if _dot(normal, u) > 0.0 else LOWER) for i, u in enumerate(columns))


def _violated_faces(columns, wrench, lo, hi, tol):
    """Active sets of the facets of the zonotope ``A [lo, hi]`` whose supporting plane ``w`` lies beyond.

    The zonotope is the intersection of the half-spaces ``n . w <= sum_i max(n . u_i lo_i, n . u_i hi_i)``
    over the facet normals ``n``; ``w`` is producible exactly when none is violated.
    """
    violated = []
    for free, normal in _facets(columns):
        support = 0.0
        for u, low, high in zip(columns, lo, hi):
            along = _dot(normal, u)
            support += along * high if along > 0.0 else along * low
        if _dot(normal, wrench) > support + tol:
            violated.append(_face_pattern(columns, free, normal))
    return violated


def _faces(columns):
    return [_face_pattern(columns, free, normal) for free, normal in _facets(columns)]


def _face_solution(pattern, columns, wrench, lo, hi):
    """Forces on the zonotope face ``pattern`` (at most 2 free cables) nearest to ``w``, and the
    residual ``w - A f``."""
    residual = _held_residual(pattern, columns, wrench, lo, hi)
    free = [i for i, p in enumerate(pattern) if p == FREE]
    forces = [lo[i] if p == LOWER else hi[i] for i, p in enumerate(pattern)]
    if free:
        values, residual = _box_least_squares([columns[i] for i in free], residual, [lo[i] for i in free],
                                              [hi[i] for i in free])
        for i, value in zip(free, values):
            forces[i] = value
    return forces, residual


def _box_least_squares(columns, residual, lo, hi):
    """``min ||r - sum_k f_k u_k||`` over ``f`` within its bounds for one or two columns ``u_k``: the
    values and what is left of ``r``. One column: the clipped projection. Two: the unconstrained
    minimum when it lies within the bounds, else the best of the four edges (one held at a bound,
    the other clipped)."""
    if len(columns) == 1:
        u, = columns
        value = min(max(_dot(u, residual) / _dot(u, u), lo[0]), hi[0])
        return [value], [r - a * value for r, a in zip(residual, u)]
    first, second = columns
    values = _solve([[_dot(first, first), _dot(first, second)], [0.0, _dot(second, second)]],
                    [_dot(first, residual), _dot(second, residual)])
    if values is not None and all(low <= v <= high for v, low, high in zip(values, lo, hi)):
        rest = [r - a * values[0] for r, a in zip(residual, first)]
        return values, [r - b * values[1] for r, b in zip(rest, second)]
    best = None
    for held, other in ((0, 1), (1, 0)):
        for bound in (lo[held], hi[held]):
            (value,), rest = _box_least_squares([columns[other]],
                                                [r - a * bound for r, a in zip(residual, columns[held])],
                                                [lo[other]], [hi[other]])
            size = _dot(rest, rest)
            if best is None or size < best[0]:
                best = size, [bound, value] if held == 0 else [value, bound], rest
    return best[1], best[2]


def _least_squares_optimal(forces, residual, columns, lo, hi, tol):
    """KKT conditions of ``min ||w - A f||`` on the box, with a non-zero residual (so infeasible)."""
    if _dot(residual, residual) <= tol * tol:
        return False
    for f, u, low, high in zip(forces, columns, lo, hi):
        pull = _dot(u, residual)          # > 0: raising f_i would shrink the residual
        if (f < high and pull > tol) or (f > low and pull < -tol):
            return False
    return True


def _nearest_producible(columns, wrench, lo, hi, faces):
    """Bounded least squares ``min ||A f - w||``: the nearest producible wrench lies on one of the
    zonotope ``faces`` that face ``w``. Returns the forces and their face's active set."""
    best, best_pattern, best_residual = None, None, float("inf")
    for pattern in faces:
        forces, residual = _face_solution(pattern, columns, wrench, lo, hi)
        size = _dot(residual, residual)
        if best is None or size < best_residual:
            best, best_pattern, best_residual = forces, pattern, size
    return best, best_pattern
