/* The RK4 stepping and the output stage of the planar contact model
 * (core/models/planar_contact.py), statement for statement, so that the compiled and the Python
 * forms give the same floats. Built as an extension module of the package and called through
 * ctypes (core/models/planar_contact_native.py); the Python form stays the reference. Stays in
 * Python (numpy): the closed-form free flight's re-entry search (the run stops where the
 * reference searches, status PL_CHECK, and resumes at the instant found) and the output stage's
 * cos, sin and tanh (numpy's tanh is not the C library's). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "force_law.h"

/* a corner's normal force law: kind PL_KELVIN, p = (k, c): max(0, k d + c d');
 * kind PL_FORCE_LAW, p = ForceLaw.packed() (force_law.h) */
enum { PL_KELVIN = 0, PL_FORCE_LAW = 1 };
/* the vehicle and friction: m, I_z, front corner (x, y), rear corner (x, y), mu, v_reg */
enum { PV_M, PV_IZ, PV_XF, PV_YF, PV_XR, PV_YR, PV_MU, PV_VREG, PV_YD, PV_SIZE };
/* the run's state, read and written: t, (X, Y, psi, vX, vY, r), the rhs (a_X, a_Y, r', d_f,
 * d'_f, d_r, d'_r) of the last node, d_max front and rear, steps taken, free flight checked */
enum { IO_T, IO_ST, IO_F0 = IO_ST + 6, IO_DMF = IO_F0 + 7, IO_DMR, IO_NSTEPS, IO_CHECKED,
       IO_SIZE };
/* why a run returned */
enum { PL_END = 0, PL_CHECK = 1, PL_FULL = 2 };
/* a node, one row of the node table: t, state (6), rhs (7), d_max front and rear */
enum { ND_T, ND_ST, ND_F = ND_ST + 6, ND_DM = ND_F + 7, ND_SIZE = ND_DM + 2 };
/* the output stage's table, one row of n samples each: the state (X, Y, psi, vX, vY, r), d_max
 * (front, rear), cos psi, sin psi, penetration, normal force, the friction's tanh argument
 * (then its tanh), friction (each front, rear), body a_x, a_y, yaw acceleration, body v_x, v_y */
enum { OUT_ST, OUT_DM = 6, OUT_COS = 8, OUT_SIN, OUT_PEN, OUT_N = 12, OUT_TH = 14, OUT_FR = 16,
       OUT_AX = 18, OUT_AY, OUT_RDOT, OUT_VX, OUT_VY, OUT_SIZE };

static const double D_EPS_M = 1e-12;

typedef struct {
    const double *v;
    int kind_f, kind_r;
    const double *law_f, *law_r;
} model_t;

static inline double law_force(int kind, const double *p, double d, double dd, double dm)
{
    if (kind == PL_KELVIN) {
        double f = p[0] * d + p[1] * dd;
        return f > 0.0 ? f : 0.0;
    }
    return fl_force(p, d, dd, dm);
}

/* One corner at body (x, y): its penetration d and rate dd, and its normal force (and
   friction) added to the force and moment sums in the order of the Python reference. */
static inline void corner(const model_t *md, int kind, const double *law, double x, double y,
                          double Y, double s, double c, double vX, double vY, double r,
                          double dm, double *FX, double *FY, double *M, double *d, double *dd)
{
    const double *v = md->v;
    double mu = v[PV_MU], rX, rY, N, T;
    rX = x * c - y * s;
    rY = x * s + y * c;
    *d = Y + rY;
    *dd = vY + r * rX;
    if (*d > -D_EPS_M) {
        N = law_force(kind, law, *d, *dd, dm > *d ? dm : *d);
        if (N > 0.0) {
            *FY -= N;
            *M -= rX * N;
            if (mu != 0.0) {
                T = -mu * N * tanh((vX - r * rY) / v[PV_VREG]);
                *FX += T;
                *M += Y * T;
            }
        }
    }
}

/* (a_X, a_Y, r', d_front, d'_front, d_rear, d'_rear) of a state (X does not enter) */
static void rhs(const model_t *md, double Y, double psi, double vX, double vY, double r,
                double dmf, double dmr, double *out)
{
    const double *v = md->v;
    double s = sin(psi), c = cos(psi), FX = 0.0, FY = 0.0, M = 0.0;
    corner(md, md->kind_f, md->law_f, v[PV_XF], v[PV_YF], Y, s, c, vX, vY, r, dmf,
           &FX, &FY, &M, &out[3], &out[4]);
    corner(md, md->kind_r, md->law_r, v[PV_XR], v[PV_YR], Y, s, c, vX, vY, r, dmr,
           &FX, &FY, &M, &out[5], &out[6]);
    out[0] = FX / v[PV_M];
    out[1] = FY / v[PV_M];
    out[2] = M / v[PV_IZ] - v[PV_YD] * r;
}

static void rk4(const model_t *md, const double *st, const double *f0, double h, double dmf,
                double dmr, double *out)
{
    double X = st[0], Y = st[1], psi = st[2], vX = st[3], vY = st[4], r = st[5];
    double a1X = f0[0], a1Y = f0[1], a1r = f0[2], hh = 0.5 * h, h6, q[7];
    double a2X, a2Y, a2r, a3X, a3Y, a3r, a4X, a4Y, a4r;
    double v2X, v2Y, r2, v3X, v3Y, r3, v4X, v4Y, r4;
    rhs(md, Y + hh * vY, psi + hh * r, vX + hh * a1X, vY + hh * a1Y, r + hh * a1r, dmf, dmr, q);
    a2X = q[0]; a2Y = q[1]; a2r = q[2];
    v2X = vX + hh * a1X; v2Y = vY + hh * a1Y; r2 = r + hh * a1r;
    rhs(md, Y + hh * v2Y, psi + hh * r2, vX + hh * a2X, vY + hh * a2Y, r + hh * a2r, dmf, dmr,
        q);
    a3X = q[0]; a3Y = q[1]; a3r = q[2];
    v3X = vX + hh * a2X; v3Y = vY + hh * a2Y; r3 = r + hh * a2r;
    v4X = vX + h * a3X; v4Y = vY + h * a3Y; r4 = r + h * a3r;
    rhs(md, Y + h * v3Y, psi + h * r3, v4X, v4Y, r4, dmf, dmr, q);
    a4X = q[0]; a4Y = q[1]; a4r = q[2];
    h6 = h / 6.0;
    out[0] = X + h6 * (vX + 2.0 * (v2X + v3X) + v4X);
    out[1] = Y + h6 * (vY + 2.0 * (v2Y + v3Y) + v4Y);
    out[2] = psi + h6 * (r + 2.0 * (r2 + r3) + r4);
    out[3] = vX + h6 * (a1X + 2.0 * (a2X + a3X) + a4X);
    out[4] = vY + h6 * (a1Y + 2.0 * (a2Y + a3Y) + a4Y);
    out[5] = r + h6 * (a1r + 2.0 * (a2r + a3r) + a4r);
}

/* the cubic Hermite interpolant on [0, h] (planar_contact._hermite with t0 = 0) */
static double hermite(double h, double y0, double y1, double d0, double d1, double t)
{
    double s = (t - 0.0) / h, s2 = s * s, s3 = s * s * s;
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * y0 + (s3 - 2.0 * s2 + s) * h * d0
            + (-2.0 * s3 + 3.0 * s2) * y1 + (s3 - s2) * h * d1);
}

static void put(double *row, double t, const double *st, const double *f, double dmf,
                double dmr)
{
    int j;
    row[ND_T] = t;
    for (j = 0; j < 6; j++)
        row[ND_ST + j] = st[j];
    for (j = 0; j < 7; j++)
        row[ND_F + j] = f[j];
    row[ND_DM] = dmf;
    row[ND_DM + 1] = dmr;
}

/* Steps from the state in io until t_end, until the free flight needs its re-entry check
 * (PL_CHECK: io holds the node just written, the caller finds the instant) or until the node
 * table of cap rows is full (PL_FULL). n0 = 0 starts: the rhs of io's state at t = 0 with
 * d_max = 0 is node 0. jump_to (not NaN): first move in closed form to jump_to and write that
 * node. Returns the node count (rows from n0 on are written); the caller leaves room for two
 * rows. */
long planar_run(const double *veh, int kind_f, const double *law_f, int kind_r,
                const double *law_r, double h_max, double t_end, double jump_to, double *io,
                long n0, long cap, double *nodes, int *status)
{
    model_t md = {veh, kind_f, kind_r, law_f, law_r};
    double t = io[IO_T], st[6], f0[7], f1[7], nw[6], dmf = io[IO_DMF], dmr = io[IO_DMR];
    double n_steps = io[IO_NSTEPS];
    int checked = io[IO_CHECKED] != 0.0, j, i, it;
    long n = n0;
    for (j = 0; j < 6; j++)
        st[j] = io[IO_ST + j];
    for (j = 0; j < 7; j++)
        f0[j] = io[IO_F0 + j];
    *status = PL_END;
    if (n == 0) {
        rhs(&md, st[1], st[2], st[3], st[4], st[5], dmf, dmr, f0);
        put(nodes + ND_SIZE * n++, t, st, f0, dmf, dmr);
    }
    if (!isnan(jump_to)) {
        double dt = jump_to - t;
        st[0] = st[0] + st[3] * dt;
        st[1] = st[1] + st[4] * dt;
        st[2] = st[2] + st[5] * dt;
        t = jump_to;
        rhs(&md, st[1], st[2], st[3], st[4], st[5], dmf, dmr, f0);
        put(nodes + ND_SIZE * n++, t, st, f0, dmf, dmr);
    }
    while (t < t_end) {
        double h = t_end - t < h_max ? t_end - t : h_max;
        int in_contact;
        if (n >= cap) {
            *status = PL_FULL;
            break;
        }
        rk4(&md, st, f0, h, dmf, dmr, nw);
        rhs(&md, nw[1], nw[2], nw[3], nw[4], nw[5], dmf, dmr, f1);
        /* a corner entering contact inside the step: split the step at the entry instant */
        for (i = 3; i <= 5; i += 2) {
            if (f0[i] < -D_EPS_M && f1[i] > -D_EPS_M) {
                double lo = 0.0, hi = h;
                for (it = 0; it < 40; it++) {
                    double mid = 0.5 * (lo + hi);
                    if (hermite(h, f0[i], f1[i], f0[i + 1], f1[i + 1], mid) < 0.0)
                        lo = mid;
                    else
                        hi = mid;
                }
                if (hi < h) {
                    h = hi;
                    rk4(&md, st, f0, h, dmf, dmr, nw);
                    rhs(&md, nw[1], nw[2], nw[3], nw[4], nw[5], dmf, dmr, f1);
                }
            }
        }
        n_steps += 1.0;
        t += h;
        for (j = 0; j < 6; j++)
            st[j] = nw[j];
        if (f1[3] > dmf || f1[5] > dmr) {
            dmf = f1[3] > dmf ? f1[3] : dmf;
            dmr = f1[5] > dmr ? f1[5] : dmr;
            rhs(&md, st[1], st[2], st[3], st[4], st[5], dmf, dmr, f1);
        }
        for (j = 0; j < 7; j++)
            f0[j] = f1[j];
        put(nodes + ND_SIZE * n++, t, st, f0, dmf, dmr);
        in_contact = f0[1] != 0.0 || f0[3] > -D_EPS_M || f0[5] > -D_EPS_M;
        if (in_contact) {
            checked = 0;
        } else if (!checked && t < t_end) {
            checked = 1;
            *status = PL_CHECK;
            break;
        }
    }
    io[IO_T] = t;
    for (j = 0; j < 6; j++)
        io[IO_ST + j] = st[j];
    for (j = 0; j < 7; j++)
        io[IO_F0 + j] = f0[j];
    io[IO_DMF] = dmf;
    io[IO_DMR] = dmr;
    io[IO_NSTEPS] = n_steps;
    io[IO_CHECKED] = checked;
    return n;
}

/* The state and d_max at the n output times t (increasing; planar_contact._interpolate) into
 * the output rows OUT_ST.. and OUT_DM..: before contact uniform motion from node 0, after it
 * cubic Hermite interpolation between the nn >= 2 nodes at min(t, t_last) (the time
 * derivative of the state is (vX, vY, r, a_X, a_Y, r')), the node interval being numpy's
 * searchsorted(t_nodes, t, "right") - 1 clipped to [0, nn - 2] (a walk along the nodes: both
 * times increase). */
void planar_interpolate(long nn, const double *nodes, long n, const double *t, double *out)
{
    const double *first = nodes, *last = nodes + ND_SIZE * (nn - 1);
    double *dm = out + OUT_DM * n;
    long q, i, lo = 0;
    int j;
    for (q = 0; q < n; q++) {
        const double *a, *b;
        double h, s, s2, s3, c0, c1, c2, c3, tq = t[q];
        if (tq < 0.0) {
            for (j = 0; j < 6; j++)
                out[j * n + q] = first[ND_ST + j];
            out[q] += first[ND_ST + 3] * tq;
            out[n + q] += first[ND_ST + 4] * tq;
            dm[q] = dm[n + q] = 0.0;
            continue;
        }
        if (last[ND_T] < tq)
            tq = last[ND_T];
        while (lo < nn && nodes[ND_SIZE * lo + ND_T] <= tq)
            lo++;
        i = lo - 1;
        if (i < 0)
            i = 0;
        if (i > nn - 2)
            i = nn - 2;
        a = nodes + ND_SIZE * i;
        b = a + ND_SIZE;
        h = b[ND_T] - a[ND_T];
        s = (tq - a[ND_T]) / h;
        s2 = s * s;
        s3 = s * s * s;
        c0 = 2.0 * s3 - 3.0 * s2 + 1.0;
        c1 = (s3 - 2.0 * s2 + s) * h;
        c2 = -2.0 * s3 + 3.0 * s2;
        c3 = (s3 - s2) * h;
        for (j = 0; j < 6; j++) {
            /* d/dt of state j: the velocities (state 3..5), then the accelerations (rhs 0..2) */
            double da = j < 3 ? a[ND_ST + 3 + j] : a[ND_F + j - 3];
            double db = j < 3 ? b[ND_ST + 3 + j] : b[ND_F + j - 3];
            out[j * n + q] = (c0 * a[ND_ST + j] + c1 * da + c2 * b[ND_ST + j] + c3 * db);
        }
        dm[q] = a[ND_DM];
        dm[n + q] = a[ND_DM + 1];
    }
}

/* The Kelvin law of the output stage: numpy's maximum(0, k d + c d') (NaN passes through). */
static inline double kelvin_max(const double *p, double d, double dd)
{
    double f = p[0] * d + p[1] * dd;
    return (f >= 0.0 || isnan(f)) ? f : 0.0;
}

/* Per corner (front, then rear; planar_contact._sample) from the output rows of the state,
 * d_max, cos and sin: the penetration, the normal force (zero where clear) and the friction's
 * tanh argument. */
void planar_corners(const double *veh, int kind_f, const double *law_f, int kind_r,
                    const double *law_r, long n, double *out)
{
    const double *Y = out + n, *vX = out + 3 * n, *vY = out + 4 * n, *r = out + 5 * n;
    const double *c = out + OUT_COS * n, *s = out + OUT_SIN * n;
    long q;
    int j;
    for (j = 0; j < 2; j++) {
        double x = veh[j ? PV_XR : PV_XF], y = veh[j ? PV_YR : PV_YF];
        int kind = j ? kind_r : kind_f;
        const double *law = j ? law_r : law_f, *dmax = out + (OUT_DM + j) * n;
        double *pen = out + (OUT_PEN + j) * n, *nrm = out + (OUT_N + j) * n;
        double *arg = out + (OUT_TH + j) * n;
        for (q = 0; q < n; q++) {
            double rX = x * c[q] - y * s[q], rY = x * s[q] + y * c[q];
            double d = Y[q] + rY, dd = vY[q] + r[q] * rX, N = 0.0;
            if (d > -D_EPS_M)
                N = kind == PL_KELVIN ? kelvin_max(law, d, dd)
                                      : fl_force(law, d, dd, d > dmax[q] ? d : dmax[q]);
            pen[q] = d;
            nrm[q] = N;
            arg[q] = (vX[q] - r[q] * rY) / veh[PV_VREG];
        }
    }
}

/* The rest of the output stage from the corners' normal forces: the friction mu N tanh (the
 * OUT_TH rows hold the tanh, which numpy computed; zero without friction), the body-frame
 * accelerations, the yaw acceleration and the body-frame velocity. */
void planar_accelerations(const double *veh, long n, double *out)
{
    const double *Y = out + n, *vX = out + 3 * n, *vY = out + 4 * n, *r = out + 5 * n;
    const double *c = out + OUT_COS * n, *s = out + OUT_SIN * n;
    double mu = veh[PV_MU];
    long q;
    int j;
    for (q = 0; q < n; q++) {
        double FX = 0.0, FY = 0.0, M = 0.0, aX, aY;
        for (j = 0; j < 2; j++) {
            double x = veh[j ? PV_XR : PV_XF], y = veh[j ? PV_YR : PV_YF];
            double rX = x * c[q] - y * s[q], N = out[(OUT_N + j) * n + q];
            double T = mu != 0.0 ? -mu * N * out[(OUT_TH + j) * n + q] : 0.0;
            FY -= N;
            FX += T;
            M += -rX * N + Y[q] * T;
            out[(OUT_FR + j) * n + q] = T;
        }
        aX = FX / veh[PV_M];
        aY = FY / veh[PV_M];
        out[OUT_AX * n + q] = c[q] * aX + s[q] * aY;
        out[OUT_AY * n + q] = -s[q] * aX + c[q] * aY;
        out[OUT_RDOT * n + q] = M / veh[PV_IZ] - veh[PV_YD] * r[q];
        out[OUT_VX * n + q] = c[q] * vX[q] + s[q] * vY[q];
        out[OUT_VY * n + q] = -s[q] * vX[q] + c[q] * vY[q];
    }
}

/* an importable (empty) module, so that the build and `find_spec` treat it as any other */
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_planar",
                                    "compiled RK4 of the planar contact (called through ctypes)",
                                    -1, NULL};

PyMODINIT_FUNC PyInit__planar(void) { return PyModule_Create(&module); }
