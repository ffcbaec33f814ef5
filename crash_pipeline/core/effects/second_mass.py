"""``second_mass``: an engine/powertrain on mounts inside the body that strikes the barrier."""

from __future__ import annotations

import ctypes
import math
from collections.abc import Mapping

import numpy as np

from crash_pipeline.core.effects.base import STRUCTURE, Effect, ParamSpec, TestScale
from crash_pipeline.core.effects.force_law import ForceLaw, ForceLawFn, force_law
from crash_pipeline.core.effects.interpolation import (
    ContactSolution,
    free_motion,
    free_oscillator,
    hermite,
)
from crash_pipeline.core.native import as_double_ptr, kernel

#: fixed parts of the model: engine-barrier onset, its unloading ratio k_ub / k_b, its damping
#: ratio (on m2) and the mounts' damping ratio (on the reduced mass)
ENGINE_ONSET_M = 0.02
ENGINE_UNLOAD_RATIO = 10.0
ENGINE_BARRIER_ZETA = 0.5
MOUNT_ZETA = 0.1


class SecondMass(Effect):
    """Engine m2 (part of m) on mounts k12, c12 inside the body m1 = m - m2; it strikes the
    barrier after ``gap_m`` of its own travel through a Kelvin law (k_b, c_b, 2 cm onset,
    plastic unloading at 10 k_b):
    m1 x1'' = -F1(x1) + k12 (x2 - x1) + c12 (x2' - x1'),
    m2 x2'' = -F2(x2 - gap) - k12 (x2 - x1) - c12 (x2' - x1');
    the accelerometers are on m1. Free: ``mass_kg``, ``k_n_per_m``, ``gap_m``,
    ``barrier_k_n_per_m``; ``c_ns_per_m`` and ``barrier_c_ns_per_m`` from fixed damping
    ratios unless given; neutral mass_kg -> 0."""

    name = "second_mass"
    kind = STRUCTURE
    physics = ("a second, loosely coupled mass (engine/powertrain) on mounts that strikes the "
               "barrier late and rings against the body")
    max_nfev = 30

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        m, k, cm = s.mass_kg, s.k_n_per_m, s.max_crush_m
        m2 = 0.13 * m
        k12 = m2 * (2 * math.pi * 16.0) ** 2
        return (ParamSpec("mass_kg", 0.02 * m, 0.35 * m, m2, 0.0, "kg"),
                ParamSpec("k_n_per_m", 0.01 * k12, 30.0 * k12, k12, 0.0, "N/m"),
                ParamSpec("gap_m", 0.0, 1.5 * cm, 0.7 * cm, 1.5 * cm, "m"),
                ParamSpec("barrier_k_n_per_m", 0.01 * k, 30.0 * k, 3.0 * k, 0.0, "N/m"))

    def starts(self, s: TestScale, ring_hz: float) -> list[dict[str, float]]:
        cm, m = s.max_crush_m, s.mass_kg
        m2 = 0.12 * m
        mr = m2 * (m - m2) / m
        if math.isfinite(ring_hz):   # the residual rings: start at that mount frequency
            return [{"gap_m": g * cm, "k_n_per_m": mr * (2 * math.pi * ring_hz) ** 2,
                     "mass_kg": m2} for g in (0.6, 0.9)]
        return [{"gap_m": 0.6 * cm, "k_n_per_m": mr * (2 * math.pi * 16.0) ** 2},
                {"gap_m": 1.3 * cm, "mass_kg": 0.03 * m}]     # near neutral

    def complete(self, params: Mapping[str, float], mass_kg: float) -> dict[str, float]:
        out = {k: float(v) for k, v in params.items()}
        m2 = out["mass_kg"]
        mr = m2 * (mass_kg - m2) / mass_kg
        out.setdefault("c_ns_per_m", 2.0 * MOUNT_ZETA * math.sqrt(out["k_n_per_m"] * mr))
        out.setdefault("barrier_c_ns_per_m",
                       2.0 * ENGINE_BARRIER_ZETA * math.sqrt(out["barrier_k_n_per_m"] * m2))
        return out

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        if params["gap_m"] >= s.max_crush_m:
            return [("engine gap beyond the body crush: it does not strike, it only rings on "
                     "its mounts", False)]
        return []

    def describe(self, params: Mapping[str, float]) -> str:
        return (f"m2 = {params['mass_kg']:.0f} kg on mounts of {params['k_n_per_m'] / 1e3:.0f}"
                f" kN/m, striking after {params['gap_m'] * 100:.1f} cm through "
                f"{params['barrier_k_n_per_m'] / 1e3:.0f} kN/m")

    def contact_solution(self, body_law: ForceLawFn, params: Mapping[str, float], mass_kg: float,
                         v0_mps: float, tau: float, t_end: float, h: float, tp: np.ndarray,
                         drag_after_mps2: float, state: bool = True) -> ContactSolution | None:
        """Body and engine from contact to the end (None: no engine mass, one body).
        ``state=False``: the body's acceleration and the barrier force only (positions and
        velocities on the samples are NaN: an objective needs only what is measured)."""
        sm = self.complete(params, mass_kg)
        m, m2 = mass_kg, float(sm["mass_kg"])
        if m2 <= 0.0:
            return None
        m1 = m - m2
        k12, c12 = float(sm["k_n_per_m"]), float(sm["c_ns_per_m"])
        kb = float(sm["barrier_k_n_per_m"])
        f2 = force_law(kb, float(sm["barrier_c_ns_per_m"]), onset_m=ENGINE_ONSET_M,
                       k_u=ENGINE_UNLOAD_RATIO * kb if kb > 0.0 else None)
        (tn, x1, v1, x2, v2, a1, _a2, fb, free) = _rk4_two_masses(
            body_law, f2, m1, m2, k12, c12, float(sm["gap_m"]), v0_mps, tau, t_end, h)
        ni = int(np.searchsorted(tp, tn[-1], side="right"))  # tp[:ni] <= tn[-1]
        ti = tp[:ni]
        xp, vp, ap, fp = (np.zeros(tp.size) for _ in range(4))
        xe = np.zeros(tp.size)
        if state:
            xp[:ni] = hermite(ti, tn, x1, v1)
            vp[:ni] = hermite(ti, tn, v1, a1)
            xe[:ni] = hermite(ti, tn, x2, v2)
        else:
            xp[:ni] = vp[:ni] = xe[:ni] = np.nan
        ap[:ni] = np.interp(ti, tn, a1)
        fp[:ni] = np.interp(ti, tn, fb)
        sep_v = math.nan
        if free and ni < tp.size:
            tt = tp[ni:] - tn[-1]
            vcg = (m1 * v1[-1] + m2 * v2[-1]) / m
            xcg = (m1 * x1[-1] + m2 * x2[-1]) / m
            mr = m1 * m2 / m
            q, qd, qdd = free_oscillator(tt, x2[-1] - x1[-1], v2[-1] - v1[-1], k12, c12, mr)
            x_cg, v_cg, a_cg = free_motion(tt, xcg, vcg, drag_after_mps2)
            xp[ni:] = x_cg - (m2 / m) * q
            vp[ni:] = v_cg - (m2 / m) * qd
            ap[ni:] = a_cg - (m2 / m) * qdd
            xe[ni:] = x_cg + (m1 / m) * q
            sep_v = float(v1[-1])
        return ContactSolution(x=xp, v=vp, a=ap, force=fp, separation_velocity_mps=sep_v,
                               a_first=float(a1[0]), f_first=float(fb[0]), t_nodes=tn,
                               x_nodes=x1, v_nodes=v1, extra={"engine_crush_m": xe})


def _rk4_two_masses(f1, f2, m1: float, m2: float, k12: float, c12: float, gap: float,
                    v0: float, t0: float, t_end: float, h: float):
    """Body (1) and engine (2); nodes until both are free and their CG moves away."""
    n_steps = max(1, math.ceil((t_end - t0) / h))
    lib = kernel("contact1d") if isinstance(f1, ForceLaw) and isinstance(f2, ForceLaw) \
        else None
    if lib is not None:
        return _rk4_two_masses_native(lib, f1, f2, m1, m2, k12, c12, gap, v0, t0, h, n_steps)
    x1 = x2 = 0.0
    v1 = v2 = v0
    xm1 = xm2 = 0.0
    i1, i2 = 1.0 / m1, 1.0 / m2
    m = m1 + m2

    def rhs(x1, v1, x2, v2, xm1, xm2):
        fm = k12 * (x2 - x1) + c12 * (v2 - v1)
        e = x2 - gap
        fb = f1(x1, v1, xm1 if xm1 > x1 else x1)
        fe = f2(e, v2, xm2 if xm2 > e else e) if e > 0.0 or (e == 0.0 and v2 > 0.0) else 0.0
        return (-fb + fm) * i1, (-fe - fm) * i2, fb, fe

    a1, a2, fb, fe = rhs(x1, v1, x2, v2, 0.0, 0.0)
    ts, s1, s2, s3, s4, sa, sf = [t0], [x1], [v1], [x2], [v2], [a1], [fb]
    sa2 = [a2]
    h2, h6 = 0.5 * h, h / 6.0
    t = t0
    free = False
    for _ in range(n_steps):
        k1 = (v1, a1, v2, a2)
        y = (x1 + h2 * k1[0], v1 + h2 * k1[1], x2 + h2 * k1[2], v2 + h2 * k1[3])
        r = rhs(*y, xm1, xm2)
        k2 = (y[1], r[0], y[3], r[1])
        y = (x1 + h2 * k2[0], v1 + h2 * k2[1], x2 + h2 * k2[2], v2 + h2 * k2[3])
        r = rhs(*y, xm1, xm2)
        k3 = (y[1], r[0], y[3], r[1])
        y = (x1 + h * k3[0], v1 + h * k3[1], x2 + h * k3[2], v2 + h * k3[3])
        r = rhs(*y, xm1, xm2)
        k4 = (y[1], r[0], y[3], r[1])
        x1 += h6 * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0])
        v1 += h6 * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1])
        x2 += h6 * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2])
        v2 += h6 * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3])
        t += h
        xm1 = max(xm1, x1)
        xm2 = max(xm2, x2 - gap)
        a1, a2, fb, fe = rhs(x1, v1, x2, v2, xm1, xm2)
        ts.append(t)
        s1.append(x1)
        s2.append(v1)
        s3.append(x2)
        s4.append(v2)
        sa.append(a1)
        sa2.append(a2)
        sf.append(fb)
        v_cg = (m1 * v1 + m2 * v2) / m
        if fb == 0.0 and fe == 0.0 and v1 < 0.0 and v_cg < 0.0 and v2 < 0.0:
            free = True
            break
    return (np.array(ts), np.array(s1), np.array(s2), np.array(s3), np.array(s4),
            np.array(sa), np.array(sa2), np.array(sf), free)


def _rk4_two_masses_native(lib, f1: ForceLaw, f2: ForceLaw, m1: float, m2: float, k12: float,
                           c12: float, gap: float, v0: float, t0: float, h: float,
                           n_steps: int):
    """``_rk4_two_masses`` in C (core/native/contact1d.c): the same nodes."""
    p1, p2 = np.array(f1.packed()), np.array(f2.packed())
    out = np.empty((8, n_steps + 1))
    free = ctypes.c_int(0)
    d = ctypes.c_double
    n = lib.rk4_two_masses(as_double_ptr(p1), as_double_ptr(p2), d(m1), d(m2), d(k12), d(c12),
                           d(gap), d(v0), d(t0), d(h), ctypes.c_long(n_steps),
                           *(as_double_ptr(row) for row in out), ctypes.byref(free))
    return (*(row[:n] for row in out), bool(free.value))
