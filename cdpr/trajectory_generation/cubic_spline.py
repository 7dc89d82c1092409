"""The not-a-knot cubic spline through samples, on plain floats (what ``scipy.interpolate.CubicSpline``
computes by default), for the trajectory generator inside the FMUs, which carry only the standard library.

The knot slopes solve the tridiagonal system of C2 continuity closed by the not-a-knot conditions (the
third derivative is continuous at the second and the last but one knot), by Gaussian elimination with
partial pivoting in the order of LAPACK's ``dgtsv``, which scipy calls: the coefficients come out as
scipy's, bit for bit (``tests/test_float_statics.py``). Three knots make the two conditions one: the
spline is then the parabola through them.
"""
from collections.abc import Sequence
from itertools import pairwise

from cdpr.errors import SingularMatrixError
from cdpr.linear_algebra import Matrix, solve

Cubic = tuple[float, float, float, float]     # (c3, c2, c1, c0), highest power first


def linspace(count: int) -> list[float]:
    """``count`` equally spaced knots on ``[0, 1]`` as ``numpy.linspace(0, 1, count)`` places them."""
    step = 1.0 / (count - 1)
    return [i * step for i in range(count - 1)] + [1.0]


def not_a_knot_spline(x: Sequence[float], values: Matrix) -> list[tuple[Cubic, ...]]:
    """Per interval of ``x``, per quantity, the cubic's coefficients in ``s - x_j``, highest power first.

    Parameters
    ----------
    x : sequence of float
        At least three increasing knots.
    values : sequence of sequences of float
        One row per knot, one column per quantity interpolated.

    Returns
    -------
    list of tuples of (c3, c2, c1, c0)
        ``[interval][quantity]``: ``((c3 u + c2) u + c1) u + c0`` at ``u = s - x_j`` in interval ``j``.
    """
    n = len(x)
    if n < 3:
        raise ValueError(f"{n} knots: the not-a-knot spline needs at least 3")
    dx = [b - a for a, b in pairwise(x)]
    slopes = [[(b - a) / h for a, b in zip(row0, row1)] for row0, row1, h in zip(values, values[1:], dx)]
    if n == 3:
        matrix = [[1.0, 1.0, 0.0], [dx[1], 2.0 * (dx[0] + dx[1]), dx[0]], [0.0, 1.0, 1.0]]
        columns = [solve(matrix, [2.0 * m0, 3.0 * (dx[0] * m1 + dx[1] * m0), 2.0 * m1])
                   for m0, m1 in zip(*slopes)]
        derivatives = [list(row) for row in zip(*columns)]
    else:
        d0, d1 = x[2] - x[0], x[-1] - x[-3]
        upper = [d0, *dx[:-1]]
        diagonal = [dx[1], *(2.0 * (a + b) for a, b in pairwise(dx)), dx[-2]]
        lower = [*dx[1:], d1]
        rhs = [[((dx[0] + 2.0 * d0) * dx[1] * m0 + dx[0] * dx[0] * m1) / d0 for m0, m1 in zip(*slopes[:2])]]
        rhs += [[3.0 * (b * m0 + a * m1) for m0, m1 in zip(s0, s1)]
                for a, b, s0, s1 in zip(dx, dx[1:], slopes, slopes[1:])]
        rhs.append([(dx[-1] * dx[-1] * m0 + (2.0 * d1 + dx[-1]) * dx[-2] * m1) / d1
                    for m0, m1 in zip(*slopes[-2:])])
        derivatives = _solve_tridiagonal(lower, diagonal, upper, rhs)
    coefficients = []
    for h, s0, s1, m, y in zip(dx, derivatives, derivatives[1:], slopes, values):
        interval = []
        for a, b, slope, c0 in zip(s0, s1, m, y):
            t = (a + b - 2.0 * slope) / h
            interval.append((t / h, (slope - a) / h - t, a, c0))
        coefficients.append(tuple(interval))
    return coefficients


def _solve_tridiagonal(lower: Sequence[float], diagonal: Sequence[float], upper: Sequence[float], rhs: Matrix
                      ) -> list[list[float]]:
    """Solve the tridiagonal system for every column of ``rhs`` (rows of floats), as ``dgtsv`` does.

    ``lower[i]`` and ``upper[i]`` couple rows ``i + 1, i`` and ``i, i + 1``. An interchange of rows
    ``i, i + 1`` fills the second superdiagonal, kept in ``lower[i]`` as ``dgtsv`` keeps it.
    """
    n = len(diagonal)
    dl, d, du, b = list(lower), list(diagonal), list(upper), [list(row) for row in rhs]
    for i in range(n - 1):
        if abs(d[i]) >= abs(dl[i]):
            if d[i] == 0.0:
                raise SingularMatrixError(f"the tridiagonal {n} x {n} matrix is singular (row {i + 1})")
            fact = dl[i] / d[i]
            d[i + 1] -= fact * du[i]
            b[i + 1] = [v1 - fact * v0 for v0, v1 in zip(b[i], b[i + 1])]
            dl[i] = 0.0
        else:
            fact = d[i] / dl[i]
            d[i] = dl[i]
            temp = d[i + 1]
            d[i + 1] = du[i] - fact * temp
            if i < n - 2:
                dl[i] = du[i + 1]
                du[i + 1] = -fact * dl[i]
            du[i] = temp
            b[i], b[i + 1] = b[i + 1], [v0 - fact * v1 for v0, v1 in zip(b[i], b[i + 1])]
    if d[n - 1] == 0.0:
        raise SingularMatrixError(f"the tridiagonal {n} x {n} matrix is singular (row {n})")
    x: list[list[float]] = [[]] * n          # every row is set below
    x[n - 1] = [v / d[n - 1] for v in b[n - 1]]
    x[n - 2] = [(v - du[n - 2] * w) / d[n - 2] for v, w in zip(b[n - 2], x[n - 1])]
    for i in range(n - 3, -1, -1):
        x[i] = [(v - du[i] * w1 - dl[i] * w2) / d[i] for v, w1, w2 in zip(b[i], x[i + 1], x[i + 2])]
    return x
