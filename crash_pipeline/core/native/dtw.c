/* The banded dynamic time warping of the ISO/TS 18571 magnitude score (core/iso18571.py,
 * banded_dtw), statement for statement, so that the compiled and the Python forms give the
 * same path and the same accumulated cost. Built as an extension module of the package and
 * called through ctypes (core/native/__init__.py); the Python function stays the reference.
 * The caller allocates every array; nothing here allocates. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <stdint.h>

/* Python's floor division (C's / truncates towards zero). */
static int64_t floordiv2(int64_t a)
{
    return a >= 0 ? a / 2 : -((1 - a) / 2);
}

/* numpy.minimum for operands that are not NaN (finite curves give finite or +inf costs and
 * sums): at equal values both give the first operand. */
static double np_minimum(double a, double b)
{
    return b < a ? b : a;
}

/* x and y (n samples each), band already clipped to [0, n - 1]. Work arrays: dirs
 * (2n - 1) x (band + 1), los (2n - 1), bufs 3 x (n + 2) (all filled here), path_i and path_j
 * (2n - 1). Writes the accumulated cost to *total and the path from (n-1, n-1) back to (0, 0)
 * into path_i/path_j; returns its length, or -1 if the trace-back leaves the band (only
 * possible when a cost overflows to inf, where the caller falls back to the reference).
 * x and y must be finite: the minima here do not propagate NaN as numpy's do. */
int banded_dtw(const double *x, const double *y, int64_t n, int64_t band, int8_t *dirs,
               int64_t *los, double *bufs, int64_t *path_i, int64_t *path_j, double *total)
{
    const int64_t n_diag = 2 * n - 1, width = band + 1, stride = n + 2;
    int64_t ranges[3][2] = {{1, 0}, {1, 0}, {1, 0}};
    int64_t k, r, i, j, p;
    for (r = 0; r < 3 * stride; r++)
        bufs[r] = INFINITY;
    for (k = 0; k < n_diag; k++) {
        int64_t lo = 0, hi = n - 1, t;
        /* three distinct rows of bufs */
        double *restrict cur = bufs + (k % 3) * stride;
        const double *restrict prev1 = bufs + ((k + 2) % 3) * stride;
        const double *restrict prev2 = bufs + ((k + 1) % 3) * stride;
        int8_t *restrict drow = dirs + k * width;
        if (k - (n - 1) > lo)
            lo = k - (n - 1);
        t = floordiv2(k - band + 1);
        if (t > lo)
            lo = t;
        if (k < hi)
            hi = k;
        t = floordiv2(k + band);
        if (t < hi)
            hi = t;
        for (i = ranges[k % 3][0] + 1; i < ranges[k % 3][1] + 2; i++)
            cur[i] = INFINITY;
        los[k] = lo;
        if (k == 0) {
            double cost = x[0] - y[0];
            cost *= cost;
            cur[1] = cost;
            drow[0] = 2;
        } else {
            for (i = lo; i <= hi; i++) {
                double cost = x[i] - y[k - i], v = prev1[i], h = prev1[i + 1], d = prev2[i];
                double best = np_minimum(np_minimum(v, h), d);
                cost *= cost;
                cur[i + 1] = best + cost;
                int not_v = v != best, not_h = h != best;
                drow[i - lo] = (int8_t)(not_v + (not_v & not_h));  /* 0, or 1 (h), or 2 */
            }
        }
        ranges[k % 3][0] = lo;
        ranges[k % 3][1] = hi;
    }
    *total = bufs[((n_diag - 1) % 3) * stride + n];

    i = j = n - 1;
    p = 0;
    path_i[0] = i;
    path_j[0] = j;
    while (i || j) {
        int64_t kk = i + j, col, hi = n - 1, t = floordiv2(kk + band);
        int8_t step;
        if (kk < hi)
            hi = kk;
        if (t < hi)
            hi = t;
        col = i - los[kk];
        if (col < 0 || i > hi)  /* outside the cells written on this diagonal */
            return -1;
        step = dirs[kk * width + col];
        if (step == 0) {
            i -= 1;
        } else if (step == 1) {
            j -= 1;
        } else {
            i -= 1;
            j -= 1;
        }
        if (i < 0 || j < 0 || p + 1 >= n_diag)
            return -1;
        p += 1;
        path_i[p] = i;
        path_j[p] = j;
    }
    return (int)(p + 1);
}
