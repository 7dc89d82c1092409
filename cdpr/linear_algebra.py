"""Small dense linear solves on plain floats, for the code that runs inside the FMUs (which carry only
the standard library): the statics' Newton steps (5 x 5) and the conventional scheme's tensions (3 x 3).
"""


class SingularMatrixError(ArithmeticError):
    """A linear system without a unique solution (a zero pivot after partial pivoting)."""


def solve(matrix, rhs):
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
