/* The contact force law of core/effects/force_law.py, operation for operation (the Python
 * class is the reference; the differential tests hold the two equal to the bit).
 * p: k, c, c2, x_h, k2, k_u, n, onset_m, phi; k_u and phi are NaN when not given. */
#ifndef CRASH_PIPELINE_FORCE_LAW_H
#define CRASH_PIPELINE_FORCE_LAW_H

#include <math.h>

enum { FL_K, FL_C, FL_C2, FL_XH, FL_K2, FL_KU, FL_N, FL_ONSET, FL_PHI, FL_SIZE };

static inline double fl_onset(const double *p, double x)
{
    double x_on = p[FL_ONSET], u;
    if (x >= x_on)
        return 1.0;
    u = x / x_on;
    return u * u * (3.0 - 2.0 * u);
}

static inline double fl_envelope(const double *p, double x)
{
    double f = p[FL_K] * x;
    if (p[FL_K2] > 0.0 && x > p[FL_XH])
        f += p[FL_K2] * (x - p[FL_XH]);
    return p[FL_ONSET] > 0.0 ? f * fl_onset(p, x) : f;
}

static inline double fl_force(const double *p, double x, double v, double xm)
{
    double s, f_el, f;
    int has_ku = !isnan(p[FL_KU]), has_phi = !isnan(p[FL_PHI]);
    if (x < 0.0 || (x == 0.0 && v <= 0.0))
        return 0.0;
    s = p[FL_ONSET] > 0.0 ? fl_onset(p, x) : 1.0;
    if ((has_ku || has_phi) && x < xm) {
        double f_m = fl_envelope(p, xm), d, u;
        d = has_phi ? (1.0 - p[FL_PHI]) * xm : p[FL_N] * f_m / p[FL_KU];
        if (d > xm)
            d = xm;
        if (d <= 0.0)
            return 0.0;
        u = (x - (xm - d)) / d;
        if (u <= 0.0)
            return 0.0;
        f_el = f_m * (p[FL_N] == 1.0 ? u : pow(u, p[FL_N]));
    } else {
        f_el = fl_envelope(p, x);
    }
    f = f_el + s * (p[FL_C] * v + p[FL_C2] * v * fabs(v));
    return f > 0.0 ? f : 0.0;
}

#endif
