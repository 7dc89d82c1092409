/* Port of cdpr/trajectory_generation/cubic_spline.py: the not-a-knot cubic spline through samples (scipy's CubicSpline), the
 * knot slopes from the tridiagonal system solved in the order of LAPACK's dgtsv. */
#include <math.h>
#include <stdlib.h>

#include "ports.h"

/* _solve_tridiagonal(lower, diagonal, upper, rhs) for the m columns of b (n rows), in place: b becomes x */
static int solve_tridiagonal(Instance *c, int n, int m, double *dl, double *d, double *du, double *b)
{
    for (int i = 0; i < n - 1; i++) {
        double *row = b + (size_t)i * m, *next = row + m;
        if (fabs(d[i]) >= fabs(dl[i])) {
            if (d[i] == 0.0) {
                native_refuse(c, "the tridiagonal %d x %d matrix is singular (row %d)", n, n, i + 1);
                return PORT_SINGULAR;
            }
            double fact = dl[i] / d[i];
            d[i + 1] -= fact * du[i];
            for (int q = 0; q < m; q++)
                next[q] = next[q] - fact * row[q];
            dl[i] = 0.0;
        } else {
            double fact = d[i] / dl[i];
            d[i] = dl[i];
            double temp = d[i + 1];
            d[i + 1] = du[i] - fact * temp;
            if (i < n - 2) {
                dl[i] = du[i + 1];
                du[i + 1] = -fact * dl[i];
            }
            du[i] = temp;
            for (int q = 0; q < m; q++) {              /* b[i], b[i + 1] = b[i + 1], b[i] - fact b[i + 1] */
                double v0 = row[q], v1 = next[q];
                row[q] = v1;
                next[q] = v0 - fact * v1;
            }
        }
    }
    if (d[n - 1] == 0.0) {
        native_refuse(c, "the tridiagonal %d x %d matrix is singular (row %d)", n, n, n);
        return PORT_SINGULAR;
    }
    double *last = b + (size_t)(n - 1) * m, *before = last - m;
    for (int q = 0; q < m; q++)
        last[q] = last[q] / d[n - 1];
    for (int q = 0; q < m; q++)
        before[q] = (before[q] - du[n - 2] * last[q]) / d[n - 2];
    for (int i = n - 3; i >= 0; i--) {
        double *row = b + (size_t)i * m;
        for (int q = 0; q < m; q++)
            row[q] = (row[q] - du[i] * row[m + q] - dl[i] * row[2 * m + q]) / d[i];
    }
    return 0;
}

int not_a_knot_spline(Instance *c, int n, int m, const double *x, const double *values, double *coefficients)
{
    /* dx, its copies the solve overwrites (dl, d, du) and the slopes and derivatives, n rows of m */
    double *dx = malloc(sizeof(double) * ((size_t)4 * n + (size_t)2 * n * m));
    if (!dx)
        return native_refuse(c, "out of memory for a spline of %d knots", n);
    double *dl = dx + n, *d = dl + n, *du = d + n, *slopes = du + n, *derivatives = slopes + (size_t)n * m;
    int status = 0;
    for (int i = 0; i < n - 1; i++) {
        dx[i] = x[i + 1] - x[i];
        for (int q = 0; q < m; q++)
            slopes[(size_t)i * m + q] = (values[(size_t)(i + 1) * m + q] - values[(size_t)i * m + q]) / dx[i];
    }
    if (n == 3) {
        const double matrix[9] = {1.0, 1.0, 0.0, dx[1], 2.0 * (dx[0] + dx[1]), dx[0], 0.0, 1.0, 1.0};
        for (int q = 0; q < m && !status; q++) {
            double m0 = slopes[q], m1 = slopes[m + q], rhs[3] = {2.0 * m0, 3.0 * (dx[0] * m1 + dx[1] * m0), 2.0 * m1};
            double column[3];
            status = solve(c, 3, matrix, rhs, column);
            for (int k = 0; k < 3; k++)
                derivatives[(size_t)k * m + q] = column[k];
        }
    } else {
        double d0 = x[2] - x[0], d1 = x[n - 1] - x[n - 3];
        du[0] = d0;
        for (int i = 1; i < n - 1; i++)
            du[i] = dx[i - 1];
        d[0] = dx[1];
        for (int i = 1; i < n - 1; i++)
            d[i] = 2.0 * (dx[i - 1] + dx[i]);
        d[n - 1] = dx[n - 3];
        for (int i = 0; i < n - 2; i++)
            dl[i] = dx[i + 1];
        dl[n - 2] = d1;
        for (int q = 0; q < m; q++) {
            double m0 = slopes[q], m1 = slopes[m + q];
            derivatives[q] = ((dx[0] + 2.0 * d0) * dx[1] * m0 + dx[0] * dx[0] * m1) / d0;
            for (int i = 1; i < n - 1; i++) {
                double a = dx[i - 1], b = dx[i], s0 = slopes[(size_t)(i - 1) * m + q], s1 = slopes[(size_t)i * m + q];
                derivatives[(size_t)i * m + q] = 3.0 * (b * s0 + a * s1);
            }
            m0 = slopes[(size_t)(n - 3) * m + q], m1 = slopes[(size_t)(n - 2) * m + q];
            derivatives[(size_t)(n - 1) * m + q] = (dx[n - 2] * dx[n - 2] * m0 + (2.0 * d1 + dx[n - 2]) * dx[n - 3] * m1)
                                                   / d1;
        }
        status = solve_tridiagonal(c, n, m, dl, d, du, derivatives);
    }
    for (int i = 0; i < n - 1 && !status; i++) {
        double h = dx[i];
        for (int q = 0; q < m; q++) {
            double a = derivatives[(size_t)i * m + q], b = derivatives[(size_t)(i + 1) * m + q];
            double slope = slopes[(size_t)i * m + q], t = (a + b - 2.0 * slope) / h;
            double *out = coefficients + ((size_t)i * m + q) * 4;
            out[0] = t / h, out[1] = (slope - a) / h - t, out[2] = a, out[3] = values[(size_t)i * m + q];
        }
    }
    free(dx);
    return status;
}
