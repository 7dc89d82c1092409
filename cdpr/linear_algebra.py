"""Small dense linear solves on plain floats, for the code that runs inside the FMUs (which carry only
the standard library): the statics' Newton steps (5 x 5), the conventional scheme's tensions (3 x 3)
and the least-norm solves of the tension solvers' closed forms (2 or 3 rows, up to 8 columns).
"""
import math
from collections.abc import Sequence

from cdpr.errors import SingularMatrixError

Matrix = Sequence[Sequence[float]]    # rows of floats

# a row whose part independent of the rows before is below this fraction of the largest row adds no rank
RANK_CUT = 1e-12


def solve(matrix: Matrix, rhs: Sequence[float]) -> list[float]:
    """Solve ``matrix z = rhs`` by Gaussian elimination with partial pivoting.

    Parameters
    ----------
    matrix : sequence of n sequences of n float
        Rows of a square matrix (left unchanged).
    rhs : sequence of n float

    Returns
    -------
    list of n float

    Raises
    ------
    SingularMatrixError
        When a pivot is exactly zero.
    """
    n = len(rhs)
    rows = [[*row, b] for row, b in zip(matrix, rhs)]
    for k in range(n):
        pivot = max(range(k, n), key=lambda i: abs(rows[i][k]))
        if rows[pivot][k] == 0.0:
            raise SingularMatrixError(f"the {n} x {n} matrix is singular (column {k + 1})")
        rows[k], rows[pivot] = rows[pivot], rows[k]
        top = rows[k]
        for row in rows[k + 1:]:
            factor = row[k] / top[k]
            for j in range(k + 1, n + 1):
                row[j] -= factor * top[j]
    z = [0.0] * n
    for k in reversed(range(n)):
        row = rows[k]
        z[k] = (row[n] - sum(row[j] * z[j] for j in range(k + 1, n))) / row[k]
    return z


def least_norm(matrix: Matrix, rhs: Sequence[float]) -> tuple[list[float], list[float], int]:
    """The least-norm least-squares solution ``x = A^+ b`` of a short, wide system of any rank.

    Orthonormalizes the rows of ``A`` by modified Gram-Schmidt, largest remaining row first and each
    new direction orthogonalized twice, so that ``A = L Q^T`` with ``Q`` orthonormal to rounding: the
    error in ``x`` grows with the condition number of ``A``, not its square as on the normal equations.

    Parameters
    ----------
    matrix : sequence of d sequences of m float
        Rows of ``A`` (left unchanged), ``d <= m``.
    rhs : sequence of d float
        ``b``.

    Returns
    -------
    x : list of m float
        ``A^+ b``: the solution of ``A x = b`` of least norm, or the least-squares one when ``b`` is
        not in the range of ``A``.
    nu : list of d float
        The least-norm ``nu`` with ``x = A^T nu`` (the multipliers of the equality constraints).
    rank : int
        The number of rows kept; a row whose part independent of the rows kept before is below
        :data:`RANK_CUT` of the largest row adds none.
    """
    d = len(matrix)
    remainders = [list(row) for row in matrix]
    scale = max((_norm(row) for row in remainders), default=0.0)
    basis: list[list[float]] = []
    coefficients: list[list[float]] = [[] for _ in range(d)]     # matrix[i] = sum_k coefficients[i][k] basis[k]
    unused = list(range(d))
    while unused:
        pivot = max(unused, key=lambda i: _norm(remainders[i]))
        if not _norm(remainders[pivot]) > RANK_CUT * scale:
            break
        unused.remove(pivot)
        direction = remainders[pivot]
        for k, q in enumerate(basis):                     # the second orthogonalization
            c = dot(direction, q)
            coefficients[pivot][k] += c
            direction = [v - c * e for v, e in zip(direction, q)]
        length = _norm(direction)
        remainders[pivot] = direction
        q = [v / length for v in direction]
        for i in range(d):
            c = dot(remainders[i], q)
            coefficients[i].append(c)
            remainders[i] = [v - c * e for v, e in zip(remainders[i], q)]
        basis.append(q)
    rank = len(basis)
    if rank == 0:
        return [0.0] * len(matrix[0]), [0.0] * d, 0
    if rank == d:
        coordinates = solve(coefficients, rhs)
        nu = solve([list(column) for column in zip(*coefficients)], coordinates)
    else:
        # A x = L c in the least-squares sense, L of full column rank: its normal equations
        gram = [[dot(a, b) for b in zip(*coefficients)] for a in zip(*coefficients)]
        coordinates = solve(gram, [dot(column, rhs) for column in zip(*coefficients)])
        weights = solve(gram, coordinates)
        nu = [dot(row, weights) for row in coefficients]
    x = [sum(ck * q[j] for ck, q in zip(coordinates, basis)) for j in range(len(basis[0]))]
    return x, nu, rank


def dot(a: Sequence[float], b: Sequence[float]) -> float:
    """``sum(a_i b_i)`` of two sequences of float."""
    return sum(u * v for u, v in zip(a, b))


def _norm(a: Sequence[float]) -> float:
    return math.sqrt(dot(a, a))
