/* Ports of cdpr/tension_distribution/solvers.py: Pott's closed form and his improved closed form, and the
 * bounded minimum-2-norm tensions ("qp": the kernel cdpr_tension_distribution, and where it finds the wrench
 * out of reach the phase-1 LP by a bounded-variable primal simplex), for A t = w with the d = 3 rows of a
 * rigid body. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "distribution.h"
#include "ports.h"

#define D 3
#define SIZE (N_CABLES + 2 * D)             /* the simplex's variables: tensions, then e+ and e- per row */

typedef struct {
    double tension, wrench;
} Tolerances;

static double dot(int m, const double *a, const double *b)
{
    double sum = 0.0;
    for (int i = 0; i < m; i++)
        sum += a[i] * b[i];
    return sum;
}

/* max(a, b) as Python's builtin: a unless b is larger (NaN stays where it is) */
static double larger(double a, double b)
{
    return b > a ? b : a;
}

static Tolerances tolerances(const double (*A)[N_CABLES], const double *t_min, const double *t_max)
{
    double low = fabs(t_min[0]), high = fabs(t_max[0]), widest = 0.0;
    for (int i = 1; i < N_CABLES; i++)
        low = larger(low, fabs(t_min[i])), high = larger(high, fabs(t_max[i]));
    Tolerances tol = {1e-10 * larger(larger(1.0, low), high), 0.0};
    for (int p = 0; p < D; p++) {
        double sum = 0.0;
        for (int i = 0; i < N_CABLES; i++)
            sum += fabs(A[p][i]);
        widest = p ? larger(widest, sum) : sum;
    }
    tol.wrench = tol.tension * widest;
    return tol;
}

static void clipped(double *t, const double *t_min, const double *t_max)
{
    for (int i = 0; i < N_CABLES; i++) {
        double raised = t_min[i] > t[i] ? t_min[i] : t[i];       /* min(max(v, lo), hi) */
        t[i] = t_max[i] < raised ? t_max[i] : raised;
    }
}

/* A's columns of the cables in free (count of them), row after row */
static void columns_of(const double (*A)[N_CABLES], const int *free, int count, double *columns)
{
    for (int p = 0; p < D; p++)
        for (int k = 0; k < count; k++)
            columns[p * count + k] = A[p][free[k]];
}

/* _closed_form(A, w, t_min, t_max, tol, improve) */
static int closed_form(Instance *c, const double (*A)[N_CABLES], const double *w, const double *t_min,
                       const double *t_max, Tolerances tol, int improve, double *t, int *solved)
{
    int free[N_CABLES], count = N_CABLES;
    double remaining[D], columns[D * N_CABLES], middle[N_CABLES], rhs[D], deviation[N_CABLES], free_t[N_CABLES];
    for (int i = 0; i < N_CABLES; i++)
        t[i] = 0.0, free[i] = i;
    memcpy(remaining, w, sizeof remaining);
    for (;;) {
        columns_of(A, free, count, columns);
        for (int k = 0; k < count; k++)
            middle[k] = 0.5 * (t_min[free[k]] + t_max[free[k]]);
        for (int p = 0; p < D; p++)
            rhs[p] = remaining[p] - dot(count, columns + p * count, middle);
        int status = least_norm(c, D, count, columns, rhs, deviation, NULL);
        if (status)
            return status;
        for (int k = 0; k < count; k++)
            t[free[k]] = middle[k] + deviation[k], free_t[k] = t[free[k]];
        double missed = 0.0;
        for (int p = 0; p < D; p++) {
            double gap = fabs(dot(count, columns + p * count, free_t) - remaining[p]);
            missed = p ? larger(missed, gap) : gap;
        }
        if (missed > tol.wrench) {
            /* the free columns do not span the wrenches: holding the last cable lost rank, or A lacks it */
            clipped(t, t_min, t_max);
            return *solved = 0;
        }
        int worst = -1;
        double excess = -INFINITY, bound = 0.0;
        for (int k = 0; k < count; k++) {
            int i = free[k];
            double over = t[i] - t_max[i], under = t_min[i] - t[i];
            if (larger(over, under) > excess)
                worst = k, excess = larger(over, under), bound = over > under ? t_max[i] : t_min[i];
        }
        if (excess <= tol.tension || !improve || count == D) {
            clipped(t, t_min, t_max);
            *solved = excess <= tol.tension;
            return 0;
        }
        int held = free[worst];
        t[held] = bound;
        for (int k = worst; k + 1 < count; k++)
            free[k] = free[k + 1];
        count--;
        for (int p = 0; p < D; p++)
            remaining[p] = remaining[p] - A[p][held] * bound;
    }
}

static const char *matrix_repr(const double (*A)[N_CABLES], const double *w, char *buffer, size_t size)
{
    char row[512];
    size_t used = (size_t)snprintf(buffer, size, "A = [");
    for (int p = 0; p < D && used < size; p++)
        used += (size_t)snprintf(buffer + used, size - used, "%s%s", p ? ", " : "",
                                 python_list_repr(A[p], N_CABLES, row, sizeof row));
    if (used < size)
        snprintf(buffer + used, size - used, "], w = %s", python_list_repr(w, D, row, sizeof row));
    return buffer;
}

/* _nearest_producible(A, w, t_min, t_max): tensions within the bounds whose wrench misses w by the least
 * 1-norm, and that 1-norm */
static int nearest_producible(Instance *c, const double (*A)[N_CABLES], const double *w, const double *t_min,
                              const double *t_max, double *tensions, double *missed)
{
    double columns[SIZE][D], cost[SIZE], lower[SIZE], upper[SIZE], x[SIZE], residual[D];
    double matrix[D * D], transposed[D * D], rest[D], solution[D], costs[D], y[D], change[D];
    char text[REASON_CAPACITY];
    int basis[D], status;
    for (int j = 0; j < SIZE; j++) {
        for (int p = 0; p < D; p++)
            columns[j][p] = j < N_CABLES ? A[p][j] : j - N_CABLES == p ? 1.0 : j - N_CABLES - D == p ? -1.0 : 0.0;
        cost[j] = j < N_CABLES ? 0.0 : 1.0;
        lower[j] = j < N_CABLES ? t_min[j] : 0.0;
        upper[j] = j < N_CABLES ? t_max[j] : INFINITY;
        x[j] = lower[j];
    }
    for (int p = 0; p < D; p++) {
        residual[p] = w[p] - dot(N_CABLES, A[p], t_min);
        basis[p] = residual[p] >= 0.0 ? N_CABLES + p : N_CABLES + D + p;
    }
    for (int iteration = 0; iteration < 50 * SIZE; iteration++) {
        int in_basis[SIZE] = {0};
        for (int r = 0; r < D; r++)
            in_basis[basis[r]] = 1;
        for (int p = 0; p < D; p++)
            for (int r = 0; r < D; r++)
                matrix[p * D + r] = columns[basis[r]][p], transposed[r * D + p] = columns[basis[r]][p];
        for (int p = 0; p < D; p++) {
            double sum = 0.0;
            for (int j = 0; j < SIZE; j++)
                if (!in_basis[j])
                    sum += columns[j][p] * x[j];
            rest[p] = w[p] - sum;
            costs[p] = cost[basis[p]];
        }
        if ((status = solve(c, D, matrix, rest, solution)))
            return status;
        for (int r = 0; r < D; r++)
            x[basis[r]] = solution[r];
        if ((status = solve(c, D, transposed, costs, y)))
            return status;
        int entering = -1;
        double sign = 0.0;
        for (int j = 0; j < SIZE && entering < 0; j++) {
            if (in_basis[j])
                continue;
            double reduced = cost[j] - dot(D, y, columns[j]), sum = 0.0;
            for (int p = 0; p < D; p++)
                sum += fabs(y[p] * columns[j][p]);
            double slack = 1e-12 * (1.0 + sum);
            if ((x[j] == lower[j] && reduced < -slack) || (x[j] == upper[j] && reduced > slack))
                entering = j, sign = x[j] == lower[j] ? 1.0 : -1.0;
        }
        if (entering < 0) {
            double sum = 0.0;
            for (int j = N_CABLES; j < SIZE; j++)
                sum += x[j];
            memcpy(tensions, x, N_CABLES * sizeof *x);
            clipped(tensions, t_min, t_max);
            *missed = sum;
            return 0;
        }
        if ((status = solve(c, D, matrix, columns[entering], change)))
            return status;
        double biggest = 0.0;
        for (int r = 0; r < D; r++) {
            change[r] = -sign * change[r];
            biggest = r ? larger(biggest, fabs(change[r])) : fabs(change[r]);
        }
        double limit = upper[entering] - lower[entering], leaving_value = 0.0, scale = 1e-12 * biggest;
        int leaving = -1;
        for (int r = 0; r < D; r++) {
            int j = basis[r];
            double room, value;
            if (change[r] < -scale)
                room = (x[j] - lower[j]) / -change[r], value = lower[j];
            else if (change[r] > scale && upper[j] < INFINITY)
                room = (upper[j] - x[j]) / change[r], value = upper[j];
            else
                continue;
            if (room < limit || (room == limit && leaving >= 0 && j < basis[leaving]))
                limit = room, leaving = r, leaving_value = value;
        }
        if (leaving < 0 && limit == INFINITY)
            return native_refuse(c, "the simplex found an unbounded ray of a bounded problem (rounding) for %s",
                                 matrix_repr(A, w, text, sizeof text));
        if (leaving < 0) {
            x[entering] = sign > 0.0 ? upper[entering] : lower[entering];
        } else {
            x[entering] += sign * limit;
            x[basis[leaving]] = leaving_value;
            basis[leaving] = entering;
        }
    }
    return native_refuse(c, "the simplex did not settle in %d iterations for %s", 50 * SIZE,
                         matrix_repr(A, w, text, sizeof text));
}

int solve_tensions(Instance *c, const double (*A)[N_CABLES], const double *w, const double *t_min,
                   const double *t_max, const char *method, const signed char (*qp_sets)[N_CABLES],
                   double *tensions, int *solved)
{
    Tolerances tol = tolerances(A, t_min, t_max);
    if (strcmp(method, "closed_form") == 0 || strcmp(method, "improved_closed_form") == 0)
        return closed_form(c, A, w, t_min, t_max, tol, method[0] == 'i', tensions, solved);
    if (strcmp(method, "qp") != 0)
        return native_refuse(c, "method '%s' is not one of closed_form, improved_closed_form, qp, lp", method);
    /* _minimum_norm: the bounded minimum-norm tensions, or the LP's decision where they are saturated */
    signed char pattern[N_CABLES];
    if (!(cdpr_tension_distribution(D, N_CABLES, &A[0][0], w, t_min, t_max, ACTIVE_SETS_3, &qp_sets[0][0], NULL,
                                    tensions, pattern) & SATURATED)) {
        *solved = 1;
        return 0;
    }
    double missed;                               /* _feasibility */
    int status = nearest_producible(c, A, w, t_min, t_max, tensions, &missed);
    *solved = !status && missed <= tol.wrench;
    return status;
}
