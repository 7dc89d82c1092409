/* Ports of cdpr/linear_algebra.py: Gaussian elimination with partial pivoting, and the least-norm solution
 * of a short, wide system by modified Gram-Schmidt. Matrices are rows of doubles, one after the other. */
#include <math.h>

#include "ports.h"

#define RANK_CUT 1e-12

/* solve(matrix, rhs), SingularMatrixError's message in the reason */
int solve(Instance *c, int n, const double *matrix, const double *rhs, double *z)
{
    double rows[MAX_ROWS + N_CABLES][MAX_ROWS + N_CABLES + 1];
    int order[MAX_ROWS + N_CABLES];          /* rows[order[i]] is the i-th row after the swaps */
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++)
            rows[i][j] = matrix[i * n + j];
        rows[i][n] = rhs[i];
        order[i] = i;
    }
    for (int k = 0; k < n; k++) {
        int pivot = k;                       /* max(range(k, n), key=abs): the first of the largest */
        for (int i = k + 1; i < n; i++)
            if (fabs(rows[order[i]][k]) > fabs(rows[order[pivot]][k]))
                pivot = i;
        if (rows[order[pivot]][k] == 0.0) {
            native_refuse(c, "the %d x %d matrix is singular (column %d)", n, n, k + 1);
            return PORT_SINGULAR;
        }
        int swapped = order[k];
        order[k] = order[pivot], order[pivot] = swapped;
        const double *top = rows[order[k]];
        for (int i = k + 1; i < n; i++) {
            double *row = rows[order[i]], factor = row[k] / top[k];
            for (int j = k + 1; j <= n; j++)
                row[j] -= factor * top[j];
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        const double *row = rows[order[k]];
        double sum = 0.0;
        for (int j = k + 1; j < n; j++)
            sum += row[j] * z[j];
        z[k] = (row[n] - sum) / row[k];
    }
    return 0;
}

static double dot(int m, const double *a, const double *b)
{
    double sum = 0.0;
    for (int i = 0; i < m; i++)
        sum += a[i] * b[i];
    return sum;
}

static double norm(int m, const double *a)
{
    return sqrt(dot(m, a, a));
}

/* least_norm(matrix, rhs): x = A^+ b of a d x m matrix, d <= m, and nu with x = A^T nu (NULL: not wanted,
 * computed all the same: its solve may refuse, as the Python's does) */
int least_norm(Instance *c, int d, int m, const double *matrix, const double *rhs, double *x, double *nu)
{
    double remainders[MAX_ROWS][N_CABLES], basis[MAX_ROWS][N_CABLES], coefficients[MAX_ROWS][MAX_ROWS];
    double scale = 0.0, coefficient[MAX_ROWS];
    int unused[MAX_ROWS], n_unused = d, rank = 0;
    for (int i = 0; i < d; i++) {
        for (int j = 0; j < m; j++)
            remainders[i][j] = matrix[i * m + j];
        unused[i] = i;
        double length = norm(m, remainders[i]);
        if (i == 0 || length > scale)         /* max(..., default=0.0) */
            scale = length;
    }
    while (n_unused) {
        int at = 0;                            /* max(unused, key=norm): the first of the largest */
        for (int u = 1; u < n_unused; u++)
            if (norm(m, remainders[unused[u]]) > norm(m, remainders[unused[at]]))
                at = u;
        int pivot = unused[at];
        if (!(norm(m, remainders[pivot]) > RANK_CUT * scale))
            break;
        for (int u = at; u + 1 < n_unused; u++)
            unused[u] = unused[u + 1];
        n_unused--;
        double direction[N_CABLES];
        for (int j = 0; j < m; j++)
            direction[j] = remainders[pivot][j];
        for (int k = 0; k < rank; k++) {       /* the second orthogonalization */
            double cosine = dot(m, direction, basis[k]);
            coefficients[pivot][k] += cosine;
            for (int j = 0; j < m; j++)
                direction[j] = direction[j] - cosine * basis[k][j];
        }
        double length = norm(m, direction);
        for (int j = 0; j < m; j++) {
            remainders[pivot][j] = direction[j];
            basis[rank][j] = direction[j] / length;
        }
        for (int i = 0; i < d; i++) {
            double cosine = dot(m, remainders[i], basis[rank]);
            coefficients[i][rank] = cosine;
            for (int j = 0; j < m; j++)
                remainders[i][j] = remainders[i][j] - cosine * basis[rank][j];
        }
        rank++;
    }
    double multipliers[MAX_ROWS], square[MAX_ROWS * MAX_ROWS] = {0.0}, column[MAX_ROWS], weights[MAX_ROWS];
    int status;
    nu = nu ? nu : multipliers;
    if (rank == 0) {
        for (int j = 0; j < m; j++)
            x[j] = 0.0;
        for (int i = 0; i < d; i++)
            nu[i] = 0.0;
        return 0;
    }
    if (rank == d) {
        for (int i = 0; i < d; i++)
            for (int k = 0; k < d; k++)
                square[i * d + k] = coefficients[i][k];
        status = solve(c, d, square, rhs, coefficient);
        for (int i = 0; i < d; i++)             /* the transpose */
            for (int k = 0; k < d; k++)
                square[i * d + k] = coefficients[k][i];
        if (!status)
            status = solve(c, d, square, coefficient, nu);
    } else {
        /* A x = L c in the least-squares sense, L of full column rank: its normal equations */
        for (int a = 0; a < rank; a++) {
            double sum = 0.0;
            for (int b = 0; b < rank; b++) {
                double g = 0.0;
                for (int i = 0; i < d; i++)
                    g += coefficients[i][a] * coefficients[i][b];
                square[a * rank + b] = g;
            }
            for (int i = 0; i < d; i++)
                sum += coefficients[i][a] * rhs[i];
            column[a] = sum;
        }
        status = solve(c, rank, square, column, coefficient);
        if (!status)
            status = solve(c, rank, square, coefficient, weights);
        for (int i = 0; !status && i < d; i++)
            nu[i] = dot(rank, coefficients[i], weights);
    }
    if (status)
        return status;
    for (int j = 0; j < m; j++) {
        double sum = 0.0;
        for (int k = 0; k < rank; k++)
            sum += coefficient[k] * basis[k][j];
        x[j] = sum;
    }
    return 0;
}
