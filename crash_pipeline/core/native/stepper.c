/* The contact phase of KelvinStepper.advance (core/models/stepper.py), statement for statement,
 * so that the compiled and the Python forms give the same floats. The transition matrices
 * expm(A h) come from Python (Kelvin1D._phi, one per distinct sub-step), and so do the root
 * findings: this loop only notes the step in which v crosses 0 (maximum crush, the first time)
 * and stops at the step in which F = k x + c v reaches 0 (separation), leaving both to the
 * caller. Built as an extension module of the package and called through ctypes
 * (core/native/__init__.py); the Python method stays the reference. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <stdint.h>

/* Samples 0..n-1 (all at t >= 0): sample i takes nsub[i] sub-steps of hs[i] with the matrix
 * phi[4 * idx[i]] (p00, p01, p10, p11). st = (xs, vs, tc) in and out. find_max: the maximum
 * crush is still to find; *max_found = 1 and ev[0..3] = (x, v, t, h) at the start of the step
 * in which it lies. Returns n, or the sample in which the contact separates (then ev[4..7] =
 * (x, v, t, h) at the start of that step, st holds the state before it and tc = t[i]). */
long kelvin_contact(const double *t, const double *hs, const int64_t *nsub, const int64_t *idx,
                    const double *phi, long n, double k, double c, int unilateral,
                    int find_max, double *st, double *x, double *v, double *f,
                    unsigned char *con, int *max_found, double *ev)
{
    double xs = st[0], vs = st[1], tc = st[2];
    long i;
    *max_found = 0;
    for (i = 0; i < n; i++) {
        int64_t s, ns = nsub[i];
        if (ns) {
            const double *p = phi + 4 * idx[i];
            double p00 = p[0], p01 = p[1], p10 = p[2], p11 = p[3], h = hs[i];
            for (s = 0; s < ns; s++) {
                double xn = p00 * xs + p01 * vs;
                double vn = p10 * xs + p11 * vs;
                if (find_max && vs > 0.0 && 0.0 >= vn) {
                    ev[0] = xs; ev[1] = vs; ev[2] = tc; ev[3] = h;
                    *max_found = 1;
                    find_max = 0;
                }
                if (unilateral && k * xn + c * vn <= 0.0) {
                    ev[4] = xs; ev[5] = vs; ev[6] = tc; ev[7] = h;
                    st[0] = xs; st[1] = vs; st[2] = t[i];
                    return i;
                }
                xs = xn;
                vs = vn;
                tc = tc + h;
            }
            tc = t[i]; /* no drift from summing sub-steps */
        }
        x[i] = xs;
        v[i] = vs;
        f[i] = k * xs + c * vs;
        con[i] = 1;
    }
    st[0] = xs; st[1] = vs; st[2] = tc;
    return n;
}

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_stepper",
                                    "compiled exact discretisation of the 1D Kelvin model "
                                    "(called through ctypes)", -1, NULL};

PyMODINIT_FUNC PyInit__stepper(void) { return PyModule_Create(&module); }
