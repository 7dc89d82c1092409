"""Tension distribution for any number of cables ``n`` and of degrees of freedom ``m < n``.

The structure matrix ``A`` (m x n: paper A's ``S``, Pott's ``A^T``) maps the cable tensions ``t`` to the
wrench they exert on the end-effector. The tensions must produce the wrench ``w`` within their bounds::

    A t = w,   t_min <= t <= t_max

the convention of :func:`cdpr.tension_distribution.minimum_norm.tension_distribution` (``A f = w``). Pott
writes ``A^T f + w = 0`` with ``w`` the external wrench on the platform: his ``w`` is our ``-w``. When any
tensions exist they form a polytope of dimension up to ``n - m``; :func:`solve_tensions` picks one of them
by one of four methods (:data:`METHODS`):

``"closed_form"``
    Pott, Bruckmann and Mikelsons (2009), "Closed-form force distribution for parallel wire robots":
    ``t = t_m + A^+ (w - A t_m)`` with ``t_m = (t_min + t_max)/2``, the solution of ``A t = w`` nearest the
    middle of the bounds. It fails when that point leaves the bounds, even if other tensions would do.
``"improved_closed_form"``
    Pott (2014), "An improved force distribution algorithm for over-constrained cable-driven parallel
    robots": while the closed form leaves the bounds, hold the worst violating cable at the bound it
    crossed and solve again for the remaining cables, down to redundancy 0 (one square solve).
``"qp"``
    The bounded minimum-2-norm tensions, ``min ||t||^2`` subject to ``A t = w`` and the bounds, by the
    library's one algorithm for it (:mod:`cdpr.tension_distribution.minimum_norm`, exact, for ``m`` up
    to 3: a planar robot); unsolved exactly when ``"lp"`` is.
``"lp"``
    The feasibility test: is there any ``t`` within the bounds with ``A t = w`` (HiGHS)? It returns some
    such ``t`` (a vertex of the polytope, optimal in no sense), or a certificate that there is none.

An infeasible wrench is an answer, not an error: every method returns a :data:`TensionResult` that says
why it found no tensions. ``ValueError`` is kept for malformed input.

numpy throughout, for analysis; the 1 ms loops use :mod:`cdpr.tension_distribution.minimum_norm` and
:mod:`cdpr.tension_distribution.solvers` on floats.
"""
from collections import namedtuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog

from cdpr.tension_distribution.minimum_norm import tension_distribution

TensionResult = namedtuple("TensionResult", "tensions solved reason cable bound excess")
TensionResult.__doc__ = """What a tension-distribution method found.

tensions : ndarray of shape (n,) or None
    The tensions (N, or whatever unit the bounds are in), within the bounds and with ``A t = w``;
    None when the method found none.
solved : bool
    True when ``tensions`` holds a solution. False from ``"closed_form"`` or ``"improved_closed_form"``
    does not prove the wrench infeasible; False from ``"qp"`` or ``"lp"`` does.
reason : str
    Empty when solved, else why not, naming the cables and bounds with their values.
cable, bound : int and str, or None
    The cable index and the bound (``"t_min"`` or ``"t_max"``) a closed form violated, the worst one
    at its last solve; None when solved or when ``"qp"``/``"lp"`` prove the wrench infeasible (then no
    single cable is to blame: ``reason`` names the bound each cable is pushed against).
excess : float
    0 when solved. How far from a solution otherwise: the closed forms, by how much tension ``cable``
    crosses ``bound``; ``"qp"``/``"lp"``, the 1-norm of the wrench that the nearest producible wrench
    misses (units of ``w``).
"""

METHODS = ("closed_form", "improved_closed_form", "qp", "lp")


def solve_tensions(structure_matrix: ArrayLike, wrench: ArrayLike, t_min: ArrayLike, t_max: ArrayLike,
                   method: str = "qp") -> TensionResult:
    """Cable tensions ``t`` with ``A t = w`` and ``t_min <= t <= t_max``, by one of :data:`METHODS`.

    Parameters
    ----------
    structure_matrix : array_like of shape (m, n)
        ``A``, with ``1 <= m < n`` and full row rank ``m``. Column ``i`` is the wrench of a unit tension in
        cable ``i``: for a planar rigid body the rows are force x (N/N), force y (N/N), moment (N m/N).
    wrench : array_like of shape (m,)
        ``w``, the wrench the cables must produce (N, N m): the negative of the external wrench.
    t_min, t_max : float or array_like of shape (n,)
        Tension bounds (N), ``t_min < t_max`` for every cable.
    method : str
        One of :data:`METHODS`; see the module docstring.

    Returns
    -------
    TensionResult

    Raises
    ------
    ValueError
        On an unknown method, mismatched shapes, values that are not finite, ``t_min >= t_max``, a
        structure matrix of rank below ``m`` (a singular pose), or ``"qp"`` on more than 3 rows.
    """
    if method not in _SOLVERS:
        raise ValueError(f"method {method!r} is not one of {', '.join(METHODS)}")
    A, w, t_min, t_max = _checked(structure_matrix, wrench, t_min, t_max)
    return _SOLVERS[method](A, w, t_min, t_max, _tolerances(A, t_min, t_max))


def _checked(structure_matrix, wrench, t_min, t_max):
    A = np.asarray(structure_matrix, dtype=float)
    if A.ndim != 2 or not 1 <= A.shape[0] < A.shape[1]:
        raise ValueError(f"structure matrix of shape {A.shape}: expected (m, n) with 1 <= m < n, "
                         f"so that the redundancy n - m is at least 1")
    m, n = A.shape
    w = np.asarray(wrench, dtype=float)
    if w.shape != (m,):
        raise ValueError(f"wrench of shape {w.shape}: expected ({m},) for a {m} x {n} structure matrix")
    t_min, t_max = _bound(t_min, n, "t_min"), _bound(t_max, n, "t_max")
    for name, value in (("structure matrix", A), ("wrench", w), ("t_min", t_min), ("t_max", t_max)):
        if not np.all(np.isfinite(value)):
            raise ValueError(f"{name} {value.tolist()} is not finite")
    crossed = np.flatnonzero(~(t_min < t_max))
    if crossed.size:
        i = crossed[0]
        raise ValueError(f"t_min[{i}] = {t_min[i]:g} must be below t_max[{i}] = {t_max[i]:g}")
    rank = np.linalg.matrix_rank(A)
    if rank < m:
        raise ValueError(f"structure matrix {A.tolist()} has rank {rank} < m = {m}: a singular pose, "
                         f"where no tensions produce some wrenches")
    return A, w, t_min, t_max


def _bound(value, n, name):
    bound = np.asarray(value, dtype=float)
    if bound.shape not in ((), (n,)):
        raise ValueError(f"{name} of shape {bound.shape}: expected a number or ({n},), one per cable")
    return np.broadcast_to(bound, (n,)).copy()


def _tolerances(A, t_min, t_max):
    """Slack on a tension (units of t) and on a wrench (units of w): rounding, not a modelling choice."""
    tension = 1e-10 * max(1.0, np.abs(t_min).max(), np.abs(t_max).max())
    # the wrench moved when every tension moves by the tension slack
    return tension, tension * np.abs(A).sum(axis=1).max()


def _least_norm(A, r):
    """``x = A^+ r`` and ``nu`` with ``x = A^T nu``, for any rank of ``A`` (SVD, singular values cut at
    rounding level, so that a rank-deficient ``A`` gives the least-squares ``x`` and not a blow-up)."""
    u, s, vt = np.linalg.svd(A, full_matrices=False)
    keep = s > s[0] * max(A.shape) * np.finfo(float).eps
    c = (u[:, keep].T @ r) / s[keep]
    return vt[keep].T @ c, u[:, keep] @ (c / s[keep])


def _solved(t, t_min, t_max):
    # the methods accept tensions up to the tension slack outside a bound; return them on it
    return TensionResult(np.clip(t, t_min, t_max), True, "", None, None, 0.0)


def _worst_violation(t, t_min, t_max, free, tol):
    """``(cable, bound, excess, text)`` of the free cable furthest outside its bounds, or None."""
    over, under = t - t_max, t_min - t
    excess = np.where(free, np.maximum(over, under), -np.inf)
    i = int(np.argmax(excess))
    if excess[i] <= tol:
        return None
    if over[i] > under[i]:
        return i, "t_max", float(over[i]), (f"t[{i}] = {t[i]:.6g} exceeds t_max[{i}] = {t_max[i]:.6g} "
                                            f"by {over[i]:.6g}")
    return i, "t_min", float(under[i]), (f"t[{i}] = {t[i]:.6g} is below t_min[{i}] = {t_min[i]:.6g} "
                                         f"by {under[i]:.6g}")


def _closed_form(A, w, t_min, t_max, tol, improve=False):
    """Pott's closed form; with ``improve``, his improved algorithm (hold the worst cable, solve again)."""
    tol_t, tol_w = tol
    m, n = A.shape
    name = "Pott's improved closed form" if improve else "Pott's closed form"
    t = np.empty(n)
    free = np.ones(n, dtype=bool)
    remaining = w                   # the wrench left to the free cables
    held = []
    last_held = None                # the violation that made us hold the last held cable
    while True:
        t_m = 0.5 * (t_min[free] + t_max[free])
        deviation, _ = _least_norm(A[:, free], remaining - A[:, free] @ t_m)
        t[free] = t_m + deviation
        if held and np.abs(A[:, free] @ t[free] - remaining).max() > tol_w:
            # the free columns lost rank when the last cable was held (A itself has rank m), so the
            # violation that made us hold it cannot be repaired
            i, bound, excess, text = last_held
            return TensionResult(
                None, False, f"{name}: with {', '.join(held)}, the free cables "
                f"{_cable_list(np.flatnonzero(free))} cannot produce the rest of the wrench (their "
                f"columns have rank {np.linalg.matrix_rank(A[:, free])} < m = {m}), and at the solve "
                f"before, {text}", i, bound, excess)
        violation = _worst_violation(t, t_min, t_max, free, tol_t)
        if violation is None:
            return _solved(t, t_min, t_max)
        i, bound, excess, text = violation
        if not improve or np.count_nonzero(free) == m:
            holding = f"with {', '.join(held)}, " if held else ""
            return TensionResult(
                None, False, f"{name} leaves the bounds: {holding}{text} (it tries one point of the "
                f"solution set; method 'lp' decides whether any lies within the bounds)", i, bound, excess)
        t[i] = t_max[i] if bound == "t_max" else t_min[i]
        free[i] = False
        last_held = violation
        remaining = remaining - A[:, i] * t[i]
        held.append(f"t[{i}] held at {bound}[{i}] = {t[i]:.6g}")


def _improved_closed_form(A, w, t_min, t_max, tol):
    return _closed_form(A, w, t_min, t_max, tol, improve=True)


def _cable_list(cables):
    return ", ".join(f"t[{i}]" for i in cables) or "none"


def _feasibility(A, w, t_min, t_max, tol):
    """HiGHS on the phase-1 form of ``A t = w``: minimise the 1-norm of the missed wrench
    ``s+ + s-`` subject to ``A t + s+ - s- = w`` within the bounds.

    This LP always has a solution, so the answer is a number (the wrench missed) and, when it is not
    zero, its dual ``y`` (``|y_j| <= 1``, the sensitivity of that number to ``w``) is a certificate by
    strong duality: ``y . w`` exceeds the most the bounded cables produce along ``y`` by the missed amount.
    """
    m, n = A.shape
    identity = np.eye(m)
    lp = linprog(np.r_[np.zeros(n), np.ones(2 * m)], A_eq=np.hstack([A, identity, -identity]), b_eq=w,
                 bounds=list(zip(t_min, t_max)) + [(0.0, None)] * (2 * m), method="highs")
    if lp.status != 0:
        raise RuntimeError(f"HiGHS failed on the feasibility LP, which always has a solution: {lp.message}")
    if lp.fun <= tol[1]:
        return _solved(lp.x[:n], t_min, t_max)
    y = lp.eqlin.marginals
    push = A.T @ y                  # how far a unit of tension in each cable moves the wrench along y
    relevant = np.abs(push) > 1e-12 * np.abs(push).max()
    at_max, at_min = np.flatnonzero(relevant & (push > 0)), np.flatnonzero(relevant & (push < 0))
    producible = push @ np.where(push > 0, t_max, t_min)
    return TensionResult(
        None, False, f"no tensions within the bounds produce the wrench: the nearest producible wrench "
        f"misses it by {lp.fun:.6g} (1-norm). Along y = {np.array2string(y, precision=6)} the wrench needs "
        f"y.w = {y @ w:.6g}, but the cables produce at most {producible:.6g}, with {_cable_list(at_max)} "
        f"at t_max and {_cable_list(at_min)} at t_min", None, None, float(lp.fun))


def _minimum_norm(A, w, t_min, t_max, tol):
    """The bounded minimum-2-norm tensions (:func:`cdpr.tension_distribution.minimum_norm.tension_distribution`);
    where it finds the wrench outside what the bounded tensions produce, HiGHS decides and says why
    (:func:`_feasibility`).

    Why an exact active set and not a general solver, measured for n = 4, m = 2 on one machine: an active
    set took about 0.25-0.35 ms a call, scipy's SLSQP about 0.4 ms, trust-constr about 20 ms for 1e-6 and
    the HiGHS LP alone about 1.5 ms. SLSQP is as exact as its ``ftol`` (1e-7 apart from the exact answer
    on 6 cables, 3 DOF, at ftol 1e-12; tighter, it stops on line-search failures) and says nothing
    useful when the wrench is infeasible; the active sets are exact to rounding.
    """
    tensions, saturated, _ = tension_distribution(A.tolist(), w.tolist(), t_min.tolist(), t_max.tolist())
    if not saturated:
        return _solved(np.array(tensions), t_min, t_max)
    return _feasibility(A, w, t_min, t_max, tol)


_SOLVERS = {
    "closed_form": _closed_form,
    "improved_closed_form": _improved_closed_form,
    "qp": _minimum_norm,
    "lp": _feasibility,
}
