/* What Python's own arithmetic does differently from C's: math.hypot (CPython 3.11's vector_norm, not
 * libm's hypot) and repr() of a list of floats. */
#include <float.h>
#include <math.h>
#include <stdio.h>

#include "ports.h"

/* vector_norm of Modules/mathmodule.c (3.11): lossless scaling, Dekker splitting, compensated sums */
static double vector_norm(int n, double *vec, double max)
{
    const double T27 = 134217729.0;     /* ldexp(1.0, 27) + 1.0 */
    double x, scale, oldcsum, csum = 1.0, frac1 = 0.0, frac2 = 0.0, frac3 = 0.0, t, hi, lo, h;
    int max_e;
    if (isinf(max))
        return max;
    if (max == 0.0 || n <= 1)
        return max;
    frexp(max, &max_e);
    if (max_e < -1023) {                 /* ldexp(1.0, -max_e) would overflow: subnormals to normals */
        for (int i = 0; i < n; i++)
            vec[i] /= DBL_MIN;
        return DBL_MIN * vector_norm(n, vec, max / DBL_MIN);
    }
    scale = ldexp(1.0, -max_e);
    for (int i = 0; i < n; i++) {
        x = vec[i] * scale;
        t = x * T27;
        hi = t - (t - x);
        lo = x - hi;
        x = hi * hi;
        oldcsum = csum;
        csum += x;
        frac1 += (oldcsum - csum) + x;
        x = 2.0 * hi * lo;
        oldcsum = csum;
        csum += x;
        frac2 += (oldcsum - csum) + x;
        frac3 += lo * lo;
    }
    h = sqrt(csum - 1.0 + (frac1 + frac2 + frac3));
    x = h;
    t = x * T27;
    hi = t - (t - x);
    lo = x - hi;
    x = -hi * hi;
    oldcsum = csum;
    csum += x;
    frac1 += (oldcsum - csum) + x;
    x = -2.0 * hi * lo;
    oldcsum = csum;
    csum += x;
    frac2 += (oldcsum - csum) + x;
    x = -lo * lo;
    oldcsum = csum;
    csum += x;
    frac3 += (oldcsum - csum) + x;
    x = csum - 1.0 + (frac1 + frac2 + frac3);
    return (h + x / (2.0 * h)) / scale;
}

double python_hypot(int n, const double *values)
{
    double coordinates[64], max = 0.0;
    int found_nan = 0;
    for (int i = 0; i < n; i++) {
        double x = fabs(values[i]);
        coordinates[i] = x;
        found_nan |= isnan(x);
        if (x > max)
            max = x;
    }
    if (isinf(max))
        return max;
    return found_nan ? NAN : vector_norm(n, coordinates, max);
}

const char *python_list_repr(const double *values, int n, char *buffer, size_t size)
{
    char repr[REPR_CAPACITY];
    size_t used = (size_t)snprintf(buffer, size, "[");
    for (int i = 0; i < n && used < size; i++)
        used += (size_t)snprintf(buffer + used, size - used, "%s%s", i ? ", " : "", native_repr(values[i], repr,
                                                                                           sizeof repr));
    if (used < size)
        snprintf(buffer + used, size - used, "]");
    return buffer;
}
