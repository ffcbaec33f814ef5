/* The rotation steps of integrate_attitude (core/frames/attitude.py), statement for statement,
 * so that the compiled and the Python forms give the same floats. Built as an extension module
 * of the package and called through ctypes (core/native/__init__.py); the Python loop stays the
 * reference. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>

/* r <- r expm([p]x) by Rodrigues' formula, p = rotation vector of the step (rad). */
static void rotate(double *r, double px, double py, double pz)
{
    double ang = sqrt(px * px + py * py + pz * pz), kx, ky, kz, s, c1, m[9], q[9];
    int i;
    if (ang < 1e-300)
        return;
    kx = px / ang;
    ky = py / ang;
    kz = pz / ang;
    s = sin(ang);
    c1 = 1.0 - cos(ang);
    /* I + sin K + (1 - cos) K K, K = [k]x */
    m[0] = 1.0 + c1 * (-(kz * kz) - ky * ky);
    m[1] = c1 * (kx * ky) - s * kz;
    m[2] = c1 * (kx * kz) + s * ky;
    m[3] = c1 * (kx * ky) + s * kz;
    m[4] = 1.0 + c1 * (-(kz * kz) - kx * kx);
    m[5] = c1 * (ky * kz) - s * kx;
    m[6] = c1 * (kx * kz) - s * ky;
    m[7] = c1 * (ky * kz) + s * kx;
    m[8] = 1.0 + c1 * (-(ky * ky) - kx * kx);
    for (i = 0; i < 3; i++) {
        const double *a = r + 3 * i;
        q[3 * i] = a[0] * m[0] + a[1] * m[3] + a[2] * m[6];
        q[3 * i + 1] = a[0] * m[1] + a[1] * m[4] + a[2] * m[7];
        q[3 * i + 2] = a[0] * m[2] + a[1] * m[5] + a[2] * m[8];
    }
    for (i = 0; i < 9; i++)
        r[i] = q[i];
}

/* Samples 0..n-1 (t >= 0): R[i] (row-major 3x3 each) from r0 at time 0 with the rate w0 there;
 * a step of h = t[i] - t_prev > 0 rotates by its mid-step rate (w_prev + w[i]) / 2. Returns n. */
long attitude_steps(const double *t, const double *w, long n, const double *r0,
                    const double *w0, double *out)
{
    double r[9], tk = 0.0, wx = w0[0], wy = w0[1], wz = w0[2];
    long i;
    int j;
    for (j = 0; j < 9; j++)
        r[j] = r0[j];
    for (i = 0; i < n; i++) {
        double h = t[i] - tk;
        if (h > 0.0) {
            const double *wi = w + 3 * i;
            rotate(r, 0.5 * (wx + wi[0]) * h, 0.5 * (wy + wi[1]) * h, 0.5 * (wz + wi[2]) * h);
            tk = t[i];
            wx = wi[0];
            wy = wi[1];
            wz = wi[2];
        }
        for (j = 0; j < 9; j++)
            out[9 * i + j] = r[j];
    }
    return n;
}

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_attitude",
                                    "compiled attitude integration (called through ctypes)",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__attitude(void) { return PyModule_Create(&module); }
