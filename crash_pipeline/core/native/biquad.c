/* A second-order IIR section run along rows, the recursion of scipy.signal.lfilter (direct
 * form II transposed, a[0] = 1) statement for statement, so that both give the same floats:
 *     y = z0 + b0 x;   z0 = (z1 + x b1) - y a1;   z1 = x b2 - y a2.
 * The CFC filter (core/cfc.py) runs it forward and backward; lfilter stays its reference.
 * Built as an extension module of the package and called through ctypes
 * (core/native/__init__.py). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdlib.h>
#include <string.h>

/* rows x n samples in x (row-major), out to y (may be x); z: rows x 2 states in, final out. */
void biquad_rows(const double *b, const double *a, const double *x, double *y, long rows,
                 long n, double *z)
{
    const double b0 = b[0], b1 = b[1], b2 = b[2], a1 = a[1], a2 = a[2];
    long r, i;
    for (r = 0; r < rows; r++) {
        const double *xr = x + r * n;
        double *yr = y + r * n;
        double z0 = z[2 * r], z1 = z[2 * r + 1];
        for (i = 0; i < n; i++) {
            double xn = xr[i];
            double yn = z0 + b0 * xn;
            z0 = z1 + xn * b1 - yn * a1;
            z1 = xn * b2 - yn * a2;
            yr[i] = yn;
        }
        z[2 * r] = z0;
        z[2 * r + 1] = z1;
    }
}

/* numpy's summation order for a contiguous row (ndarray.sum, mean: pairwise, eight
 * accumulators; numpy/_core/src/umath/loops_utils.h.src), for n <= 128, so that the start
 * means below are numpy's floats. */
static double numpy_row_sum(const double *a, long n)
{
    long i;
    double res;
    if (n < 8) {
        res = 0.0;
        for (i = 0; i < n; i++)
            res += a[i];
        return res;
    }
    double r[8];
    for (i = 0; i < 8; i++)
        r[i] = a[i];
    for (i = 8; i < n - (n % 8); i += 8) {
        r[0] += a[i + 0]; r[1] += a[i + 1]; r[2] += a[i + 2]; r[3] += a[i + 3];
        r[4] += a[i + 4]; r[5] += a[i + 5]; r[6] += a[i + 6]; r[7] += a[i + 7];
    }
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; i++)
        res += a[i];
    return res;
}

/* One pass from the Annex's start state (cfc._annex_start_state: past inputs tab[1], tab[0],
 * past outputs `mean`), over tab[2 .. len), into out (len - 2 values). */
static void annex_pass(const double *b, const double *a, const double *tab, long len,
                       double mean, double *out)
{
    double z[2];
    z[0] = b[1] * tab[1] + b[2] * tab[0] - a[1] * mean - a[2] * mean;
    z[1] = b[2] * tab[1] - a[2] * mean;
    biquad_rows(b, a, tab + 2, out, 1, len - 2, z);
}

/* cfc._annex_filter_2d in one call (the Python form is the reference and the documentation;
 * same floats): rows x n samples in x, nadd added points at each end (3 <= nadd <= n - 1),
 * result rows x n in y. Returns 0, or -1 if out of memory. */
int annex_filter_rows(const double *b, const double *a, const double *x, double *y, long rows,
                      long n, long nadd)
{
    const long m = n + 2 * nadd;
    double *tab = malloc(sizeof(double) * (size_t)m);
    double *fwd = malloc(sizeof(double) * (size_t)m);
    double *rev = malloc(sizeof(double) * (size_t)m);
    long r, i;
    if (tab == NULL || fwd == NULL || rev == NULL) {
        free(tab); free(fwd); free(rev);
        return -1;
    }
    for (r = 0; r < rows; r++) {
        const double *xr = x + r * n;
        double *yr = y + r * n;
        /* anti-symmetric extension: Tab[nadd-i-1] = 2 S[0] - S[i+1],
         * Tab[N+nadd+i] = 2 S[N-1] - S[N-i-2] */
        for (i = 0; i < nadd; i++)
            tab[nadd - 1 - i] = 2.0 * xr[0] - xr[i + 1];
        memcpy(tab + nadd, xr, sizeof(double) * (size_t)n);
        for (i = 0; i < nadd; i++)
            tab[n + nadd + i] = 2.0 * xr[n - 1] - xr[n - 2 - i];
        const double mean_f = numpy_row_sum(tab, 10) / 10.0;
        annex_pass(b, a, tab, m, mean_f, fwd);          /* fwd[j] is FilterTab[j + 2] */
        /* the backward start mean over FilterTab[m-10:] (for m < 12 it reaches the two
         * forward start values, both mean_f) */
        const long lo = m - 12 > 0 ? m - 12 : 0, shortfall = 12 - m > 0 ? 12 - m : 0;
        const double mean_b = (numpy_row_sum(fwd + lo, (m - 2) - lo)
                               + (double)shortfall * mean_f) / 10.0;
        for (i = 0; i < m - 2; i++)
            rev[i] = fwd[m - 3 - i];                    /* rev[j] is FilterTab[m - 1 - j] */
        /* backward over rev[2 .. m - nadd); its last n outputs, reversed, are the record */
        annex_pass(b, a, rev, m - nadd, mean_b, fwd);
        for (i = 0; i < n; i++)
            yr[i] = fwd[m - nadd - 3 - i];
    }
    free(tab); free(fwd); free(rev);
    return 0;
}

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_biquad",
                                    "compiled second-order IIR section (called through ctypes)",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__biquad(void) { return PyModule_Create(&module); }
