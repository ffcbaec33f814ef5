"""The 1D Kelvin model extended by catalogue effects: one simulation routine for them all.

Baseline: m x'' = -F, F = max(0, k x + c x') while in contact, x(0) = 0, x'(0) = v0, time in
seconds from the *stated* contact, crush positive forward, a frontal impact gives a negative
acceleration. The effects contribute through their object hooks (:class:`.base.Effect`): force
terms combine into one force law, a structural effect supplies its own contact solution,
measurement effects act on the simulated accelerometer signal, environment effects on the free
motion outside the contact.

Numerics: fixed-step classical RK4 (0.5 ms for one mass, 1 ms for two; the crush history x_m
is frozen inside a step and the law uses max(x_m, x), so the force stays continuous in the
state). The state at the steps is carried to the output samples by cubic Hermite
interpolation (x with slope v, v with slope a); after separation (F = 0 moving away: it can
never touch again) the motion is solved exactly. The measured velocity and crush are the
trapezoidal integrals of the measured acceleration from t = 0 with v0, as the pipeline
integrates the data.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from crash_pipeline.core.effects.base import STRUCTURE, Signals
from crash_pipeline.core.effects.force_law import ForceLaw, ForceLawFn, force_law
from crash_pipeline.core.effects.interpolation import (
    ContactSolution,
    cumtrapz0,
    free_motion,
    hermite,
)
from crash_pipeline.core.effects.registry import ordered
from crash_pipeline.core.native import as_double_ptr, kernel
from crash_pipeline.errors import CrashInputError


@dataclass(frozen=True)
class EffectResponse:
    """Response of the extended model on the requested time base (SI, t from stated contact)."""

    t_s: np.ndarray
    accel_mps2: np.ndarray          # what the accelerometer reads (measurement effects applied)
    accel_cg_mps2: np.ndarray       # body (m1) acceleration at the CG
    velocity_mps: np.ndarray        # body velocity (true)
    crush_m: np.ndarray             # body crush (true)
    velocity_meas_mps: np.ndarray   # v0 + integral of accel_mps2 from t = 0 (as the data are)
    crush_meas_m: np.ndarray
    force_n: np.ndarray             # barrier force on the body (>= 0)
    max_crush_m: float
    t_max_crush_s: float
    separation_velocity_mps: float  # body velocity after contact (nan if still in contact)
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def _rk4_one_mass(force: ForceLawFn, m: float, v0: float, t0: float, t_end: float, h: float):
    """Nodes (t, x, v, a) from contact until separation (or t_end)."""
    n_steps = max(1, math.ceil((t_end - t0) / h))
    lib = kernel("contact1d") if isinstance(force, ForceLaw) else None
    if lib is not None:
        return _rk4_one_mass_native(lib, force, m, v0, t0, h, n_steps)
    inv_m = 1.0 / m
    x, v, xm = 0.0, v0, 0.0
    a = -force(0.0, v0, 0.0) * inv_m
    ts, xs, vs, acc = [t0], [x], [v], [a]
    h2, h6 = 0.5 * h, h / 6.0
    t = t0
    separated = False
    for _ in range(n_steps):
        k1x, k1v = v, a
        xa = x + h2 * k1x
        va = v + h2 * k1v
        k2x, k2v = va, -force(xa, va, xm if xm > xa else xa) * inv_m
        xb = x + h2 * k2x
        vb = v + h2 * k2v
        k3x, k3v = vb, -force(xb, vb, xm if xm > xb else xb) * inv_m
        xc = x + h * k3x
        vc = v + h * k3v
        k4x, k4v = vc, -force(xc, vc, xm if xm > xc else xc) * inv_m
        x += h6 * (k1x + 2.0 * (k2x + k3x) + k4x)
        v += h6 * (k1v + 2.0 * (k2v + k3v) + k4v)
        t += h
        if x > xm:
            xm = x
        a = -force(x, v, xm) * inv_m
        ts.append(t)
        xs.append(x)
        vs.append(v)
        acc.append(a)
        if a == 0.0 and v < 0.0:
            separated = True       # F = 0 moving away: it can never touch again
            break
    return np.array(ts), np.array(xs), np.array(vs), np.array(acc), separated


def _rk4_one_mass_native(lib, law: ForceLaw, m: float, v0: float, t0: float, h: float,
                         n_steps: int):
    """``_rk4_one_mass`` in C (core/native/contact1d.c): the same nodes."""
    p = np.array(law.packed())
    out = np.empty((4, n_steps + 1))
    sep = ctypes.c_int(0)
    n = lib.rk4_one_mass(as_double_ptr(p), ctypes.c_double(m), ctypes.c_double(v0),
                         ctypes.c_double(t0), ctypes.c_double(h), ctypes.c_long(n_steps),
                         *(as_double_ptr(row) for row in out), ctypes.byref(sep))
    return out[0, :n], out[1, :n], out[2, :n], out[3, :n], bool(sep.value)


def _one_mass_solution(law: ForceLaw, m: float, v0: float, tau: float, t_end: float,
                       h: float, tp: np.ndarray, drag_after: float, state: bool = True
                       ) -> ContactSolution:
    """``state=False``: the acceleration and force only (x, v on the samples are skipped, the
    interpolation is most of a simulation's cost)."""
    tn, xn, vn, an, separated = _rk4_one_mass(law, m, v0, tau, t_end, h)
    ni = int(np.searchsorted(tp, tn[-1], side="right"))  # tp[:ni] <= tn[-1] (tp increasing)
    ti = tp[:ni]
    xp = np.empty(tp.size) if state else np.full(tp.size, math.nan)
    vp = np.empty(tp.size) if state else np.full(tp.size, math.nan)
    ap = np.zeros(tp.size)
    if state:
        xp[:ni] = hermite(ti, tn, xn, vn)
        vp[:ni] = hermite(ti, tn, vn, an)
    ap[:ni] = np.interp(ti, tn, an)
    if ni < tp.size:
        tt = tp[ni:] - tn[-1]
        if separated:
            xp[ni:], vp[ni:], ap[ni:] = free_motion(tt, xn[-1], vn[-1], drag_after)
        else:
            xp[ni:] = xn[-1] + vn[-1] * tt
            vp[ni:] = vn[-1]
    return ContactSolution(x=xp, v=vp, a=ap, force=-m * ap,
                           separation_velocity_mps=float(vn[-1]) if separated else math.nan,
                           a_first=float(an[0]), f_first=float(-m * an[0]), t_nodes=tn,
                           x_nodes=xn, v_nodes=vn)


def _max_crush(sol: ContactSolution | None) -> tuple[float, float]:
    """The node maximum refined on the Hermite cubic (v = 0 crossing)."""
    if sol is None or sol.x_nodes.size < 2:
        return math.nan, math.nan
    tn, xn, vn = sol.t_nodes, sol.x_nodes, sol.v_nodes
    j = int(np.argmax(xn))
    if 0 < j < xn.size - 1 or (j == xn.size - 1 and vn[j] <= 0.0):
        j0 = max(j - 1, 0)
        tt = np.linspace(tn[j0], tn[min(j + 1, tn.size - 1)], 41)
        xx = hermite(tt, tn, xn, vn)
        i = int(np.argmax(xx))
        return float(xx[i]), float(tt[i])
    return math.nan, math.nan


def simulate(t_s: np.ndarray, mass_kg: float, v0_mps: float, k_n_per_m: float,
             c_ns_per_m: float, effects: Mapping[str, Mapping[str, float]] | None = None, *,
             yaw_rate_radps: np.ndarray | None = None,
             yaw_acc_radps2: np.ndarray | None = None, h_max_s: float | None = None
             ) -> EffectResponse:
    """Simulate the Kelvin model extended by ``effects`` ({name: {param: value}}) on ``t_s``.

    ``t_s``: increasing times from the stated contact (negative before it). Effect parameters
    by the names of the effects' specs. Measurement effects that need the rotation take the
    measured yaw rate (and its derivative; else ``np.gradient``) on ``t_s``.
    """
    return _simulate(t_s, mass_kg, v0_mps, k_n_per_m, c_ns_per_m, effects, yaw_rate_radps,
                     yaw_acc_radps2, h_max_s, accel_only=False)


def simulate_accel(t_s: np.ndarray, mass_kg: float, v0_mps: float, k_n_per_m: float,
                   c_ns_per_m: float, effects: Mapping[str, Mapping[str, float]] | None = None,
                   *, yaw_rate_radps: np.ndarray | None = None,
                   yaw_acc_radps2: np.ndarray | None = None, h_max_s: float | None = None
                   ) -> np.ndarray:
    """What the accelerometer reads: ``simulate(...).accel_mps2``, the same numbers, without
    the states, integrals and maximum crush an objective does not need."""
    return _simulate(t_s, mass_kg, v0_mps, k_n_per_m, c_ns_per_m, effects, yaw_rate_radps,
                     yaw_acc_radps2, h_max_s, accel_only=True)


def _simulate(t_s, mass_kg, v0_mps, k_n_per_m, c_ns_per_m, effects, yaw_rate_radps,
              yaw_acc_radps2, h_max_s, *, accel_only: bool):
    where = "effects.simulate"
    t = np.asarray(t_s, float)
    if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise CrashInputError(where, "t_s must be a strictly increasing 1-D array")
    fx = dict(effects or {})
    active = ordered(fx)
    m, v0 = float(mass_kg), float(v0_mps)
    k, c = float(k_n_per_m), float(c_ns_per_m)
    if not (m > 0.0 and v0 > 0.0 and k >= 0.0 and c >= 0.0):
        raise CrashInputError(where, "need mass, v0 > 0 and k, c >= 0")
    tau = 0.0
    terms: dict[str, float] = {}
    drag_before = drag_after = 0.0
    for e in active:
        p = fx[e.name]
        tau += e.contact_delay_s(p)
        terms.update(e.force_terms(p))
        before, after = e.drag_mps2(p)
        drag_before += before
        drag_after += after
    t_end = float(t[-1])
    law = force_law(k, c, **terms)  # type: ignore[arg-type]
    n = t.size
    # t is increasing: the samples from the contact on are a suffix (views, not masked copies;
    # an objective runs this thousands of times)
    j0 = int(np.searchsorted(t, tau))
    a = np.zeros(n)
    if not accel_only:
        x, v, f = np.zeros(n), np.full(n, v0), np.zeros(n)
    extra: dict[str, np.ndarray] = {}
    tp = t[j0:]
    sol: ContactSolution | None = None
    if t_end > tau:
        for e in active:
            if e.kind == STRUCTURE:
                sol = e.contact_solution(law, fx[e.name], m, v0, tau, t_end,  # type: ignore
                                         1e-3 if h_max_s is None else h_max_s, tp, drag_after,
                                         state=not accel_only)
                if sol is not None:
                    break
        if sol is None:
            sol = _one_mass_solution(law, m, v0, tau, t_end, 5e-4 if h_max_s is None
                                     else h_max_s, tp, drag_after, state=not accel_only)
        a[j0:] = sol.a
        if not accel_only:
            x[j0:], v[j0:], f[j0:] = sol.x, sol.v, sol.force
            for key, val in sol.extra.items():
                extra[key] = np.zeros(n)
                extra[key][j0:] = val
    if drag_before > 0.0:
        a[:j0] = -drag_before
        if not accel_only:
            v[:j0] = v0 + drag_before * (tau - t[:j0])
    # contact between samples: the sample before it carries the fraction w of the contact
    # value (the step smeared linearly over one interval), so outputs are continuous in tau
    j = j0
    if 0 < j < n and sol is not None:
        w = (t[j] - tau) / (t[j] - t[j - 1])
        if w > 0.0:
            a[j - 1] = w * sol.a_first + (1.0 - w) * a[j - 1] if drag_before > 0.0 \
                else w * sol.a_first
            if not accel_only:
                f[j - 1] = w * sol.f_first
    channels = {"x": a if accel_only else a.copy()}
    signals = Signals(yaw_rate_radps, yaw_acc_radps2)
    for e in active:
        e.measure(channels, t, fx[e.name], signals)
    meas = channels["x"]
    if accel_only:
        return meas
    x_max, t_max = _max_crush(sol)
    vm = v0 + cumtrapz0(t, meas)
    xmeas = cumtrapz0(t, vm)
    return EffectResponse(t_s=t, accel_mps2=meas, accel_cg_mps2=a, velocity_mps=v, crush_m=x,
                          velocity_meas_mps=vm, crush_meas_m=xmeas, force_n=f,
                          max_crush_m=x_max, t_max_crush_s=t_max,
                          separation_velocity_mps=sol.separation_velocity_mps if sol
                          else math.nan, extra=extra)
