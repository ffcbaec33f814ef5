/* A second-order IIR section run along rows, the recursion of scipy.signal.lfilter (direct
 * form II transposed, a[0] = 1) statement for statement, so that both give the same floats:
 *     y = z0 + b0 x;   z0 = (z1 + x b1) - y a1;   z1 = x b2 - y a2.
 * The CFC filter (core/cfc.py) runs it forward and backward; lfilter stays its reference.
 * Built as an extension module of the package and called through ctypes
 * (core/native/__init__.py). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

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

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_biquad",
                                    "compiled second-order IIR section (called through ctypes)",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__biquad(void) { return PyModule_Create(&module); }
