/* The bounded minimum-norm distribution (cdpr/tension_distribution/minimum_norm.py) on typed doubles.
 *
 * Each line follows the plain-float code operation for operation, in its order, so that both round
 * alike: the Python code is the reference, this is its typed copy. */
#include <math.h>

#include "minimum_norm.h"

#define FREE CDPR_TENSION_DISTRIBUTION_FREE
#define LOWER CDPR_TENSION_DISTRIBUTION_LOWER
#define UPPER CDPR_TENSION_DISTRIBUTION_UPPER
#define ROWS CDPR_TENSION_DISTRIBUTION_MAX_ROWS

/* One distribution: A (rows x n, row after row), w, the bounds. */
typedef struct {
    int rows, n;
    const double *a, *w, *lo, *hi;
} Problem;

/* Row k, column i of A. */
static double entry(const Problem *p, int k, int i)
{
    return p->a[k * p->n + i];
}

/* _dot(): sum(a_k b_k) from the first product on. */
static double dot(int rows, const double *a, const double *b)
{
    double total = a[0] * b[0];
    for (int k = 1; k < rows; k++)
        total += a[k] * b[k];
    return total;
}

static void column(const Problem *p, int i, double *u)
{
    for (int k = 0; k < p->rows; k++)
        u[k] = entry(p, k, i);
}

static double clipped(double value, double lo, double hi)
{
    double raised = lo > value ? lo : value;      /* min(max(value, lo), hi), as Python picks */
    return hi < raised ? hi : raised;
}

/* _solve(): G^-1 r by Cramer's rule (upper triangle of G read); 0 where G is degenerate. */
static int solve(int rows, double gram[ROWS][ROWS], const double *rhs, double *solution)
{
    double trace = gram[0][0], scale, det;
    for (int k = 1; k < rows; k++)
        trace += gram[k][k];
    scale = trace;
    for (int k = 1; k < rows; k++)
        scale *= trace;
    if (rows == 1) {
        det = gram[0][0];
        if (det <= CDPR_TENSION_DISTRIBUTION_DEGENERATE * scale)
            return 0;
        solution[0] = rhs[0] / det;
    } else if (rows == 2) {
        double s11 = gram[0][0], s12 = gram[0][1], s22 = gram[1][1];
        det = s11 * s22 - s12 * s12;
        if (det <= CDPR_TENSION_DISTRIBUTION_DEGENERATE * scale)
            return 0;
        solution[0] = (s22 * rhs[0] - s12 * rhs[1]) / det;
        solution[1] = (s11 * rhs[1] - s12 * rhs[0]) / det;
    } else {
        double s11 = gram[0][0], s12 = gram[0][1], s13 = gram[0][2];
        double s22 = gram[1][1], s23 = gram[1][2], s33 = gram[2][2];
        double c11 = s22 * s33 - s23 * s23, c12 = s13 * s23 - s12 * s33, c13 = s12 * s23 - s13 * s22;
        double c22 = s11 * s33 - s13 * s13, c23 = s12 * s13 - s11 * s23, c33 = s11 * s22 - s12 * s12;
        det = s11 * c11 + s12 * c12 + s13 * c13;
        if (det <= CDPR_TENSION_DISTRIBUTION_DEGENERATE * scale)
            return 0;
        solution[0] = (c11 * rhs[0] + c12 * rhs[1] + c13 * rhs[2]) / det;
        solution[1] = (c12 * rhs[0] + c22 * rhs[1] + c23 * rhs[2]) / det;
        solution[2] = (c13 * rhs[0] + c23 * rhs[1] + c33 * rhs[2]) / det;
    }
    return 1;
}

/* _held_residual(): w less what the cables held at their bounds produce. */
static void held_residual(const Problem *p, const signed char *pattern, double *residual)
{
    for (int k = 0; k < p->rows; k++)
        residual[k] = p->w[k];
    for (int i = 0; i < p->n; i++)
        if (pattern[i] != FREE) {
            double bound = pattern[i] == LOWER ? p->lo[i] : p->hi[i];
            for (int k = 0; k < p->rows; k++)
                residual[k] -= entry(p, k, i) * bound;
        }
}

/* _multipliers(): nu with A_F A_F^T nu = w - A_H t_H; 0 where the free columns do not span the rows. */
static int multipliers(const Problem *p, const signed char *pattern, double *nu)
{
    double gram[ROWS][ROWS] = {{0.0}}, residual[ROWS];
    for (int i = 0; i < p->n; i++)
        if (pattern[i] == FREE)
            for (int a = 0; a < p->rows; a++)
                for (int b = a; b < p->rows; b++)
                    gram[a][b] += entry(p, a, i) * entry(p, b, i);
    held_residual(p, pattern, residual);
    return solve(p->rows, gram, residual, nu);
}

/* (A^T nu)_i per cable. */
static void along(const Problem *p, const double *nu, double *projected)
{
    double u[ROWS] = {0.0};
    for (int i = 0; i < p->n; i++) {
        column(p, i, u);
        projected[i] = dot(p->rows, u, nu);
    }
}

/* _projections(): (A^T nu)_i per cable with the pattern's multipliers; 0 where they have none. */
static int projections(const Problem *p, const signed char *pattern, double *projected)
{
    double nu[ROWS];
    if (!multipliers(p, pattern, nu))
        return 0;
    along(p, nu, projected);
    return 1;
}

/* _kkt_solution() of the pattern's projections: 1 with the forces when they are optimal, else 0. */
static int kkt_check(const Problem *p, const signed char *pattern, const double *projected, double tol, double *forces)
{
    for (int i = 0; i < p->n; i++) {
        if (pattern[i] == FREE) {
            if (projected[i] < p->lo[i] - tol || projected[i] > p->hi[i] + tol)
                return 0;
            forces[i] = clipped(projected[i], p->lo[i], p->hi[i]);
        } else if (pattern[i] == LOWER) {
            if (projected[i] > p->lo[i] + tol)
                return 0;
            forces[i] = p->lo[i];
        } else {
            if (projected[i] < p->hi[i] - tol)
                return 0;
            forces[i] = p->hi[i];
        }
    }
    return 1;
}

/* _kkt_solution(): 1 with the forces when the pattern's minimum-norm solution is optimal, else 0. */
static int kkt_solution(const Problem *p, const signed char *pattern, double tol, double *forces)
{
    double projected[p->n];
    return projections(p, pattern, projected) && kkt_check(p, pattern, projected, tol, forces);
}

/* _pattern_of(): the active set of the multipliers nu, the least far across kept free so that `rows` are. */
static void pattern_of(const Problem *p, const double *nu, signed char *pattern)
{
    double projected[p->n];
    int free = 0;
    along(p, nu, projected);
    for (int i = 0; i < p->n; i++) {
        pattern[i] = projected[i] < p->lo[i] ? LOWER : (projected[i] > p->hi[i] ? UPPER : FREE);
        free += pattern[i] == FREE;
    }
    for (; free < p->rows; free++) {     /* sorted((violation, i))[:short]: the least violation, then index */
        int least = -1;
        double smallest = 0.0;
        for (int i = 0; i < p->n; i++)
            if (pattern[i] != FREE) {
                double below = p->lo[i] - projected[i], above = projected[i] - p->hi[i];
                double violation = above > below ? above : below;
                if (least < 0 || violation < smallest)
                    least = i, smallest = violation;
            }
        pattern[least] = FREE;
    }
}

/* _dual(): w . nu - sum_i (s_i c_i - c_i^2 / 2), s = A^T nu, c_i the clipped s_i. */
static double dual(const Problem *p, const double *nu)
{
    double total = dot(p->rows, p->w, nu), u[ROWS] = {0.0};
    for (int i = 0; i < p->n; i++) {
        double s, c;
        column(p, i, u);
        s = dot(p->rows, u, nu);
        c = clipped(s, p->lo[i], p->hi[i]);
        total -= s * c - 0.5 * c * c;
    }
    return total;
}

/* _dual_ascent(): from the multipliers of `pattern` (overwritten), Newton's method on the dual; 1 with the
 * forces and the active set in `pattern` once it meets the KKT conditions, else 0. */
static int dual_ascent(const Problem *p, signed char *pattern, double tol, double *forces)
{
    double nu[ROWS], target[ROWS], trial[ROWS], projected[p->n];
    signed char stepped[p->n];                  /* the active set a whole step was taken from */
    int whole = 0;
    if (!multipliers(p, pattern, nu))
        for (int k = 0; k < p->rows; k++)
            nu[k] = 0.0;
    for (int step = 0; step < CDPR_TENSION_DISTRIBUTION_ASCENT_STEPS; step++) {
        double start, fraction = 1.0;
        int raised = 0, same = whole;
        pattern_of(p, nu, pattern);
        for (int i = 0; i < p->n && same; i++)
            same = pattern[i] == stepped[i];
        if (same)                               /* a whole step led back to its set */
            return 0;
        if (!multipliers(p, pattern, target))
            return 0;
        along(p, target, projected);
        if (kkt_check(p, pattern, projected, tol, forces))
            return 1;
        start = dual(p, nu);
        for (int halving = 0; halving < CDPR_TENSION_DISTRIBUTION_ASCENT_HALVINGS; halving++) {
            for (int k = 0; k < p->rows; k++)
                trial[k] = nu[k] + fraction * (target[k] - nu[k]);
            if (dual(p, trial) > start) {
                raised = 1;
                break;
            }
            fraction *= 0.5;
        }
        if (!raised)
            return 0;
        for (int k = 0; k < p->rows; k++)
            nu[k] = trial[k];
        whole = fraction == 1.0;
        for (int i = 0; i < p->n; i++)
            stepped[i] = pattern[i];
    }
    return 0;
}

/* _box_least_squares(), one column: the clipped projection of r on u; r then less u times it. */
static double clipped_projection(int rows, const double *u, double lo, double hi, double *residual)
{
    double value = clipped(dot(rows, u, residual) / dot(rows, u, u), lo, hi);
    for (int k = 0; k < rows; k++)
        residual[k] -= u[k] * value;
    return value;
}

/* _box_least_squares(), two columns: the unconstrained minimum within the bounds, else the best edge. */
static void box_least_squares(int rows, const double *first, const double *second, const double *lo,
                              const double *hi, double *values, double *residual)
{
    double gram[ROWS][ROWS] = {{0.0}}, rhs[2], best = 0.0, best_values[2], best_rest[ROWS];
    const double *columns[2] = {first, second};
    int found = 0;
    gram[0][0] = dot(rows, first, first);
    gram[0][1] = dot(rows, first, second);
    gram[1][1] = dot(rows, second, second);
    rhs[0] = dot(rows, first, residual);
    rhs[1] = dot(rows, second, residual);
    if (solve(2, gram, rhs, values) && lo[0] <= values[0] && values[0] <= hi[0] && lo[1] <= values[1]
        && values[1] <= hi[1]) {
        for (int k = 0; k < rows; k++)
            residual[k] -= first[k] * values[0];
        for (int k = 0; k < rows; k++)
            residual[k] -= second[k] * values[1];
        return;
    }
    for (int held = 0; held < 2; held++)
        for (int side = 0; side < 2; side++) {
            int other = 1 - held;
            double bound = side ? hi[held] : lo[held], rest[ROWS], value, size;
            for (int k = 0; k < rows; k++)
                rest[k] = residual[k] - columns[held][k] * bound;
            value = clipped_projection(rows, columns[other], lo[other], hi[other], rest);
            size = dot(rows, rest, rest);
            if (!found || size < best) {
                found = 1, best = size;
                best_values[held] = bound, best_values[other] = value;
                for (int k = 0; k < rows; k++)
                    best_rest[k] = rest[k];
            }
        }
    values[0] = best_values[0], values[1] = best_values[1];
    for (int k = 0; k < rows; k++)
        residual[k] = best_rest[k];
}

/* _face_solution(): the forces on the zonotope face `pattern` (at most 2 free) nearest to w, and the
 * residual w - A f. */
static void face_solution(const Problem *p, const signed char *pattern, double *forces, double *residual)
{
    int free[2], n_free = 0;
    double u[2][ROWS], lo[2], hi[2], values[2];
    held_residual(p, pattern, residual);
    for (int i = 0; i < p->n; i++)
        if (pattern[i] == FREE) {
            column(p, i, u[n_free]);
            lo[n_free] = p->lo[i], hi[n_free] = p->hi[i], free[n_free++] = i;
        } else {
            forces[i] = pattern[i] == LOWER ? p->lo[i] : p->hi[i];
        }
    if (n_free == 1)
        forces[free[0]] = clipped_projection(p->rows, u[0], lo[0], hi[0], residual);
    else if (n_free == 2) {
        box_least_squares(p->rows, u[0], u[1], lo, hi, values, residual);
        forces[free[0]] = values[0], forces[free[1]] = values[1];
    }
}

/* _least_squares_optimal(): the KKT conditions of min ||w - A f|| on the box, residual non-zero. */
static int least_squares_optimal(const Problem *p, const double *forces, const double *residual, double tol)
{
    double u[ROWS];
    if (dot(p->rows, residual, residual) <= tol * tol)
        return 0;
    for (int i = 0; i < p->n; i++) {
        double pull;
        column(p, i, u);
        pull = dot(p->rows, u, residual);
        if ((forces[i] < p->hi[i] && pull > tol) || (forces[i] > p->lo[i] && pull < -tol))
            return 0;
    }
    return 1;
}

/* _facets(): the next `rows - 1` free cables in the order of itertools.combinations, 0 after the last. */
static int next_facet(int count, int n, int *free)
{
    for (int k = count - 1; k >= 0; k--)
        if (free[k] < n - count + k) {
            free[k]++;
            for (int j = k + 1; j < count; j++)
                free[j] = free[j - 1] + 1;
            return 1;
        }
    return 0;
}

/* _facets(): the normal of the facet spanned by the free columns, on the side `side` (1: negated). */
static void facet_normal(const Problem *p, const int *free, int side, double *normal)
{
    if (p->rows == 1) {
        normal[0] = 1.0;
    } else if (p->rows == 2) {
        normal[0] = -entry(p, 1, free[0]);
        normal[1] = entry(p, 0, free[0]);
    } else {
        double ax = entry(p, 0, free[0]), ay = entry(p, 1, free[0]), az = entry(p, 2, free[0]);
        double bx = entry(p, 0, free[1]), by = entry(p, 1, free[1]), bz = entry(p, 2, free[1]);
        normal[0] = ay * bz - az * by;
        normal[1] = az * bx - ax * bz;
        normal[2] = ax * by - ay * bx;
    }
    if (side)
        for (int k = 0; k < p->rows; k++)
            normal[k] = -normal[k];
}

/* _nearest_producible() over the facets of _violated_faces() (every facet when `every`): the face
 * holding the nearest producible wrench; 0 when w violates no facet and `every` is not set. */
static int nearest_producible(const Problem *p, double tol, int every, double *forces, signed char *pattern)
{
    int n = p->n, count = p->rows - 1, free[2], found = 0;
    double best = 0.0, candidate[n], residual[ROWS], normal[ROWS], u[ROWS];
    signed char face[n];
    for (int k = 0; k < count; k++)
        free[k] = k;
    do {
        for (int side = 0; side < 2; side++) {
            facet_normal(p, free, side, normal);
            if (!every) {
                double support = 0.0;
                for (int i = 0; i < n; i++) {
                    double along;
                    column(p, i, u);
                    along = dot(p->rows, normal, u);
                    support += along > 0.0 ? along * p->hi[i] : along * p->lo[i];
                }
                if (!(dot(p->rows, normal, p->w) > support + tol))
                    continue;
            }
            for (int i = 0; i < n; i++) {
                int held = 1;
                for (int k = 0; k < count; k++)
                    held &= i != free[k];
                column(p, i, u);
                face[i] = !held ? FREE : (dot(p->rows, normal, u) > 0.0 ? UPPER : LOWER);
            }
            face_solution(p, face, candidate, residual);
            double squared = dot(p->rows, residual, residual);
            if (!found || squared < best) {
                found = 1, best = squared;
                for (int i = 0; i < n; i++)
                    forces[i] = candidate[i], pattern[i] = face[i];
            }
        }
    } while (next_facet(count, n, free));
    return found;
}

int cdpr_tension_distribution(int rows, int n, const double *structure, const double *wrench, const double *lo,
                              const double *hi, int n_sets, const signed char *sets, const signed char *hint,
                              double *forces, signed char *pattern)
{
    Problem p = {rows, n, structure, wrench, lo, hi};
    int hint_free = 0;
    double most_hi = fabs(hi[0]), most_lo = fabs(lo[0]);
    for (int i = 1; i < n; i++) {
        if (fabs(hi[i]) > most_hi)
            most_hi = fabs(hi[i]);
        if (fabs(lo[i]) > most_lo)
            most_lo = fabs(lo[i]);
    }
    double tol = CDPR_TENSION_DISTRIBUTION_TOLERANCE * (1.0 + most_hi + most_lo);
    if (hint) {
        for (int i = 0; i < n; i++)
            hint_free += hint[i] == FREE;
        if (hint_free >= rows) {
            if (kkt_solution(&p, hint, tol, forces))
                return CDPR_TENSION_DISTRIBUTION_HINTED;
        } else {
            double residual[ROWS], slack = 1.0;
            face_solution(&p, hint, forces, residual);
            for (int k = 0; k < rows; k++)
                slack += fabs(wrench[k]);
            if (least_squares_optimal(&p, forces, residual, tol * slack))
                return CDPR_TENSION_DISTRIBUTION_HINTED | CDPR_TENSION_DISTRIBUTION_SATURATED;
        }
    }
    for (int i = 0; i < n; i++)
        pattern[i] = hint && hint_free >= rows ? hint[i] : FREE;
    if (dual_ascent(&p, pattern, tol, forces))
        return 0;
    if (nearest_producible(&p, tol, 0, forces, pattern))
        return CDPR_TENSION_DISTRIBUTION_SATURATED;
    for (int k = 0; k < n_sets; k++)
        if (kkt_solution(&p, sets + k * n, tol, forces)) {
            for (int i = 0; i < n; i++)
                pattern[i] = sets[k * n + i];
            return 0;
        }
    nearest_producible(&p, tol, 1, forces, pattern);     /* degenerate geometry: search every facet */
    return CDPR_TENSION_DISTRIBUTION_SATURATED;
}
