"""Distributing a planar force over redundant cables within bounds (``S f = w``, ``lo <= f <= hi``).

Paper A distributes the virtual force ``F_V`` over the four motor torques ("pseudo-inverse with the
constraint of only positive tensions"). We take the bounded minimum-2-norm solution

    minimise ||f||^2  subject to  S f = w,  lo <= f <= hi,

which is ``S^+ w`` whenever that lies inside the bounds. The problem is a strictly convex QP, so its
solution is the unique point satisfying the KKT conditions; it is found exactly by testing the KKT
conditions on active sets (cables held at a bound), the previous step's set first. Along a
trajectory the set rarely changes, so one 2x2 solve usually settles it.

When no ``f`` within the bounds produces ``w`` (the force lies outside the zonotope ``S [lo, hi]``),
the best effort is the bounded least-squares solution ``min ||S f - w||`` (the nearest producible
force), reported with ``saturated = True``. Written on plain floats for the 1 ms loop.
"""
from collections.abc import Sequence
from functools import lru_cache
from itertools import combinations, product

FREE, LOWER, UPPER = 0, -1, 1


@lru_cache(maxsize=None)
def active_sets(n: int) -> tuple[tuple[int, ...], ...]:
    """Every assignment of (free, lower, upper) with at least two free cables, fewest bounds first."""
    sets = []
    for n_bound in range(n - 1):
        for bound in combinations(range(n), n_bound):
            for sides in product((LOWER, UPPER), repeat=n_bound):
                pattern = [FREE] * n
                for i, side in zip(bound, sides):
                    pattern[i] = side
                sets.append(tuple(pattern))
    return tuple(sets)


def _kkt_solution(pattern, ux, uy, w1, w2, lo, hi, tol):
    """The minimum-norm solution with ``pattern``'s cables at their bounds, or None if not optimal."""
    r1, r2 = w1, w2
    s11 = s12 = s22 = 0.0
    for p, uxi, uyi, l, h in zip(pattern, ux, uy, lo, hi):
        if p == FREE:
            s11 += uxi * uxi
            s12 += uxi * uyi
            s22 += uyi * uyi
        else:
            b = l if p == LOWER else h
            r1 -= uxi * b
            r2 -= uyi * b
    det = s11 * s22 - s12 * s12
    if det <= 1e-12 * (s11 + s22) ** 2:
        return None
    nu1 = (s22 * r1 - s12 * r2) / det
    nu2 = (s11 * r2 - s12 * r1) / det
    forces = []
    for p, uxi, uyi, l, h in zip(pattern, ux, uy, lo, hi):
        projected = uxi * nu1 + uyi * nu2          # (S^T nu)_i, the unconstrained optimum of cable i
        if p == FREE:
            if projected < l - tol or projected > h + tol:
                return None
            forces.append(min(max(projected, l), h))
        elif p == LOWER:
            if projected > l + tol:               # the bound would not be pushing: not optimal
                return None
            forces.append(l)
        else:
            if projected < h - tol:
                return None
            forces.append(h)
    return forces


def tension_distribution(ux: Sequence[float], uy: Sequence[float], w1: float, w2: float, lo: Sequence[float],
                         hi: Sequence[float], hint: tuple[int, ...] | None = None
                         ) -> tuple[list[float], bool, tuple[int, ...]]:
    """Bounded minimum-norm forces ``f`` with ``S f = w`` for a planar structure matrix ``S = [u_i]``.

    Parameters
    ----------
    ux, uy : sequence of float
        Columns ``u_i`` of the 2xn structure matrix.
    w1, w2 : float
        The wrench (force) to produce, in the units of ``S f``.
    lo, hi : sequence of float
        Bounds per cable, ``lo_i < hi_i``.
    hint : tuple, optional
        The active set returned by the previous call, tried first.

    Returns
    -------
    forces : list of float
        Within ``[lo, hi]``; exactly ``S f = w`` unless saturated.
    saturated : bool
        True when no bounded ``f`` produces ``w``; ``forces`` then minimise ``||S f - w||``.
    active_set : tuple
        The active set of this solution (``0`` free, ``-1`` at lower, ``1`` at upper; when
        saturated, that of the zonotope edge holding the nearest force): pass it back as ``hint``
        at the next call.
    """
    tol = 1e-12 * (1.0 + max(abs(v) for v in hi) + max(abs(v) for v in lo))
    if hint is not None and hint.count(FREE) > 1:
        forces = _kkt_solution(hint, ux, uy, w1, w2, lo, hi, tol)
        if forces is not None:
            return forces, False, hint
    elif hint is not None:
        forces, r1, r2 = _edge_solution(hint, ux, uy, w1, w2, lo, hi)
        if _least_squares_optimal(hint, forces, ux, uy, r1, r2, lo, hi, tol * (1.0 + abs(w1) + abs(w2))):
            return forces, True, hint
    violated = _violated_edges(ux, uy, w1, w2, lo, hi, tol)
    if not violated:
        for pattern in active_sets(len(ux)):
            forces = _kkt_solution(pattern, ux, uy, w1, w2, lo, hi, tol)
            if forces is not None:
                return forces, False, pattern
        violated = _all_edges(ux, uy, lo, hi)       # degenerate geometry: search every edge
    forces, pattern = _nearest_producible(ux, uy, w1, w2, lo, hi, violated)
    return forces, True, pattern


def _edge_pattern(ux, uy, n1, n2, j):
    """Active set of the zonotope edge with outward normal ``n``: cable ``j`` free, the others at the
    bound that pushes furthest along ``n``."""
    return tuple(FREE if i == j else (UPPER if n1 * uxi + n2 * uyi > 0.0 else LOWER)
                 for i, (uxi, uyi) in enumerate(zip(ux, uy)))


def _violated_edges(ux, uy, w1, w2, lo, hi, tol):
    """Edges of the zonotope ``S [lo, hi]`` whose supporting line ``w`` lies beyond.

    The zonotope is the intersection of the half-planes ``n . w <= sum_i max(n . u_i lo_i, n . u_i hi_i)``
    with ``n`` normal to a generator ``u_j``; ``w`` is producible exactly when none is violated.
    """
    violated = []
    for j, (uxj, uyj) in enumerate(zip(ux, uy)):
        for n1, n2 in ((-uyj, uxj), (uyj, -uxj)):
            support = 0.0
            for uxi, uyi, l, h in zip(ux, uy, lo, hi):
                d = n1 * uxi + n2 * uyi
                support += d * h if d > 0.0 else d * l
            if n1 * w1 + n2 * w2 > support + tol:
                violated.append(_edge_pattern(ux, uy, n1, n2, j))
    return violated


def _all_edges(ux, uy, lo, hi):
    return [_edge_pattern(ux, uy, n1, n2, j) for j, (uxj, uyj) in enumerate(zip(ux, uy))
            for n1, n2 in ((-uyj, uxj), (uyj, -uxj))]


def _edge_solution(pattern, ux, uy, w1, w2, lo, hi):
    """Forces on the zonotope edge ``pattern`` nearest to ``w`` and the residual ``w - S f``."""
    r1, r2 = w1, w2
    for p, uxi, uyi, l, h in zip(pattern, ux, uy, lo, hi):
        if p != FREE:
            b = l if p == LOWER else h
            r1 -= uxi * b
            r2 -= uyi * b
    forces = []
    for p, uxi, uyi, l, h in zip(pattern, ux, uy, lo, hi):
        if p == FREE:
            free = min(max((uxi * r1 + uyi * r2) / (uxi * uxi + uyi * uyi), l), h)
            r1 -= uxi * free
            r2 -= uyi * free
            forces.append(free)
        else:
            forces.append(l if p == LOWER else h)
    return forces, r1, r2


def _least_squares_optimal(pattern, forces, ux, uy, r1, r2, lo, hi, tol):
    """KKT conditions of ``min ||w - S f||`` on the box, with a non-zero residual (so infeasible)."""
    if r1 * r1 + r2 * r2 <= tol * tol:
        return False
    for f, uxi, uyi, l, h in zip(forces, ux, uy, lo, hi):
        pull = uxi * r1 + uyi * r2          # > 0: raising f_i would shrink the residual
        if (f < h and pull > tol) or (f > l and pull < -tol):
            return False
    return True


def _nearest_producible(ux, uy, w1, w2, lo, hi, edges):
    """Bounded least squares ``min ||S f - w||``: the nearest producible force lies on one of the
    zonotope ``edges`` that face ``w`` (one cable free, clipped to its bounds, the rest at bounds).
    Returns the forces and their edge's active set."""
    best, best_pattern, best_residual = None, None, float("inf")
    for pattern in edges:
        forces, r1, r2 = _edge_solution(pattern, ux, uy, w1, w2, lo, hi)
        residual = r1 * r1 + r2 * r2
        if best is None or residual < best_residual:
            best, best_pattern, best_residual = forces, pattern, residual
    return best, best_pattern
