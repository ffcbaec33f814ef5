/* The fixed-step RK4 of the extended 1D model (core/effects/kelvin_extended.py and
 * second_mass.py), statement for statement, so that the compiled and the Python forms give the
 * same floats. Built as an extension module of the package and called through ctypes
 * (core/native/__init__.py); the Python functions stay the reference. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "force_law.h"

/* Nodes (t, x, v, a) from contact until separation or n_steps steps; returns the node count
 * (<= n_steps + 1), *separated = 1 if it stopped at separation. */
long rk4_one_mass(const double *law, double m, double v0, double t0, double h, long n_steps,
                  double *ts, double *xs, double *vs, double *as, int *separated)
{
    double inv_m = 1.0 / m, x = 0.0, v = v0, xm = 0.0, t = t0;
    double a = -fl_force(law, 0.0, v0, 0.0) * inv_m, h2 = 0.5 * h, h6 = h / 6.0;
    long i, n = 1;
    ts[0] = t; xs[0] = x; vs[0] = v; as[0] = a;
    *separated = 0;
    for (i = 0; i < n_steps; i++) {
        double k1x = v, k1v = a, xa, va, k2x, k2v, xb, vb, k3x, k3v, xc, vc, k4x, k4v;
        xa = x + h2 * k1x;
        va = v + h2 * k1v;
        k2x = va; k2v = -fl_force(law, xa, va, xm > xa ? xm : xa) * inv_m;
        xb = x + h2 * k2x;
        vb = v + h2 * k2v;
        k3x = vb; k3v = -fl_force(law, xb, vb, xm > xb ? xm : xb) * inv_m;
        xc = x + h * k3x;
        vc = v + h * k3v;
        k4x = vc; k4v = -fl_force(law, xc, vc, xm > xc ? xm : xc) * inv_m;
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x);
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v);
        t += h;
        if (x > xm)
            xm = x;
        a = -fl_force(law, x, v, xm) * inv_m;
        ts[n] = t; xs[n] = x; vs[n] = v; as[n] = a;
        n++;
        if (a == 0.0 && v < 0.0) {
            *separated = 1;
            break;
        }
    }
    return n;
}

static void rhs2(const double *f1, const double *f2, double i1, double i2, double k12,
                 double c12, double gap, double x1, double v1, double x2, double v2,
                 double xm1, double xm2, double *out)
{
    double fm = k12 * (x2 - x1) + c12 * (v2 - v1), e = x2 - gap, fb, fe;
    fb = fl_force(f1, x1, v1, xm1 > x1 ? xm1 : x1);
    fe = (e > 0.0 || (e == 0.0 && v2 > 0.0)) ? fl_force(f2, e, v2, xm2 > e ? xm2 : e) : 0.0;
    out[0] = (-fb + fm) * i1;
    out[1] = (-fe - fm) * i2;
    out[2] = fb;
    out[3] = fe;
}

/* Body (1) and engine (2); nodes until both are free and their CG moves away. Returns the node
 * count; *free_ = 1 if it stopped there. */
long rk4_two_masses(const double *f1, const double *f2, double m1, double m2, double k12,
                    double c12, double gap, double v0, double t0, double h, long n_steps,
                    double *ts, double *s1, double *s2, double *s3, double *s4, double *sa,
                    double *sa2, double *sf, int *free_)
{
    double x1 = 0.0, x2 = 0.0, v1 = v0, v2 = v0, xm1 = 0.0, xm2 = 0.0;
    double i1 = 1.0 / m1, i2 = 1.0 / m2, m = m1 + m2, h2 = 0.5 * h, h6 = h / 6.0, t = t0;
    double r[4], a1, a2, fb;
    long i, n = 1;
    rhs2(f1, f2, i1, i2, k12, c12, gap, x1, v1, x2, v2, 0.0, 0.0, r);
    a1 = r[0]; a2 = r[1]; fb = r[2];
    ts[0] = t; s1[0] = x1; s2[0] = v1; s3[0] = x2; s4[0] = v2; sa[0] = a1; sa2[0] = a2;
    sf[0] = fb;
    *free_ = 0;
    for (i = 0; i < n_steps; i++) {
        double k1[4] = {v1, a1, v2, a2}, k2[4], k3[4], k4[4], y[4], v_cg, fe;
        y[0] = x1 + h2 * k1[0]; y[1] = v1 + h2 * k1[1];
        y[2] = x2 + h2 * k1[2]; y[3] = v2 + h2 * k1[3];
        rhs2(f1, f2, i1, i2, k12, c12, gap, y[0], y[1], y[2], y[3], xm1, xm2, r);
        k2[0] = y[1]; k2[1] = r[0]; k2[2] = y[3]; k2[3] = r[1];
        y[0] = x1 + h2 * k2[0]; y[1] = v1 + h2 * k2[1];
        y[2] = x2 + h2 * k2[2]; y[3] = v2 + h2 * k2[3];
        rhs2(f1, f2, i1, i2, k12, c12, gap, y[0], y[1], y[2], y[3], xm1, xm2, r);
        k3[0] = y[1]; k3[1] = r[0]; k3[2] = y[3]; k3[3] = r[1];
        y[0] = x1 + h * k3[0]; y[1] = v1 + h * k3[1];
        y[2] = x2 + h * k3[2]; y[3] = v2 + h * k3[3];
        rhs2(f1, f2, i1, i2, k12, c12, gap, y[0], y[1], y[2], y[3], xm1, xm2, r);
        k4[0] = y[1]; k4[1] = r[0]; k4[2] = y[3]; k4[3] = r[1];
        x1 += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]);
        v1 += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]);
        x2 += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]);
        v2 += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]);
        t += h;
        if (x1 > xm1)
            xm1 = x1;
        if (x2 - gap > xm2)
            xm2 = x2 - gap;
        rhs2(f1, f2, i1, i2, k12, c12, gap, x1, v1, x2, v2, xm1, xm2, r);
        a1 = r[0]; a2 = r[1]; fb = r[2]; fe = r[3];
        ts[n] = t; s1[n] = x1; s2[n] = v1; s3[n] = x2; s4[n] = v2; sa[n] = a1; sa2[n] = a2;
        sf[n] = fb;
        n++;
        v_cg = (m1 * v1 + m2 * v2) / m;
        if (fb == 0.0 && fe == 0.0 && v1 < 0.0 && v_cg < 0.0 && v2 < 0.0) {
            *free_ = 1;
            break;
        }
    }
    return n;
}

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_contact1d",
                                    "compiled RK4 of the 1D contact (called through ctypes)",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__contact1d(void) { return PyModule_Create(&module); }
