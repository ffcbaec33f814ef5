"""Planar rigid-body contact model of an oblique or side impact on a straight rigid barrier.

Frames and conventions
----------------------
* Global frame: X along the barrier face, Y normal to it, the barrier face is the line Y = 0 and
  the car comes from Y < 0. Origin: the first contact point (the struck front corner) at t = 0.
* Body frame REP-103 (x forward, y left); yaw psi from global X, counter-clockwise positive. At
  contact psi0 = impact angle, the velocity points along the heading (no side slip), r0 = 0.
  With a positive angle the barrier is on the car's left, so the struck corners are the
  front-left (x_f = cg_to_front, +W/2) and the rear-left (x_f - L, +W/2) corner.
* Penetration of a body point (x_i, y_i): d_i = Y + x_i sin psi + y_i cos psi and
  d_i' = v_Y + r (x_i cos psi - y_i sin psi). A corner pushes only while d_i > 0.
* Time ``t_s`` is seconds from contact; samples before contact are uniform motion.

Dynamics (frictionless by default, no tyre forces)
--------------------------------------------------
    m v_X' = sum T_i,   m v_Y' = -sum N_i,   I_z r' = sum (-r_X,i N_i + Y T_i)

with r_X,i = x_i cos psi - y_i sin psi the global X lever arm of the corner, N_i = law(d_i, d_i',
d_max,i) >= 0 (default Kelvin: max(0, k d + c d')), and the optional Coulomb friction along the
face T_i = -mu N_i tanh(v_slide,i / v_reg), v_slide,i = v_X - r r_Y,i. Friction acts at the
barrier face, whose lever arm about the CG is the CG's distance -Y (hence +Y T_i).

The body-frame CG acceleration (what an accelerometer at the CG reads) is R(psi)^T a_G; an
accelerometer at (x_s, y_s) reads a_cg + r' e_z x r_s + r e_z x (r e_z x r_s).

Numerics
--------
Classical RK4 in plain floats with a fixed step (<= 0.25 ms). A force law's memory (the maximum
penetration) is frozen within a step and updated between steps, so the right-hand side stays
continuous in the state. When a corner enters contact inside a step the step is split at the
entry instant (root of the cubic Hermite interpolant of d), because the Kelvin force jumps by
c d' there. Once no corner pushes and the closed-form uniform motion brings neither corner back
to the barrier within the time window, the rest is closed form (constant velocity and yaw rate).
Outputs on the caller's time base: cubic Hermite interpolation of the state between steps, the
forces and accelerations evaluated from the interpolated state.

The stepping and the output stage run compiled (core/native/planar.c, through
:mod:`.planar_contact_native`) when the kernel is built and both corner laws are the Kelvin law
or a core ``ForceLaw``; the Python form here is the reference and gives the same floats.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crash_pipeline.core.frames import lever_arm_correction
from crash_pipeline.core.models import planar_contact_native as nat
from crash_pipeline.core.native import kernel
from crash_pipeline.errors import CrashInputError

__all__ = [
    "ForceLaw",
    "ForceLawFactory",
    "PlanarVehicle",
    "PlanarContactResult",
    "kelvin_force_law",
    "simulate_planar_contact",
]

#: normal force law of one corner: force(d_m, d_dot_mps, d_max_m) -> N >= 0 (called for d >= 0)
ForceLaw = Callable[[float, float, float], float]
#: builds a corner's force law from the baseline (k, c)
ForceLawFactory = Callable[[float, float], ForceLaw]

MAX_STEP_S = 2.5e-4
#: largest step a caller may ask for (a fit that needs speed over the last digits)
LIMIT_STEP_S = 1e-3
_D_EPS_M = 1e-12  # contact tolerance: rounding in the initial placement must not miss the jump c v


def kelvin_force_law(k_n_per_m: float, c_ns_per_m: float) -> ForceLaw:
    """Kelvin element without tension: ``max(0, k d + c d')`` (the default law)."""
    k, c = float(k_n_per_m), float(c_ns_per_m)

    def law(d: float, dd: float, d_max: float) -> float:
        f = k * d + c * dd
        return f if f > 0.0 else 0.0

    law.kelvin_kc = (k, c)  # type: ignore[attr-defined]  # lets the output stage vectorise
    return law


@dataclass(frozen=True)
class PlanarVehicle:
    """Rigid car in the plane: mass, yaw inertia and the rectangle that locates its corners."""

    mass_kg: float
    yaw_inertia_kgm2: float
    length_m: float
    width_m: float
    cg_to_front_m: float
    #: the rear corner's stiffness and damping as a multiple of the front's: a car's tail is
    #: not built like its front (1: the same element at both corners)
    rear_stiffness_ratio: float = 1.0
    #: the tyres' yaw damping, I_z r' gains -I_z r / tau: this is 1 / tau (1/s; 0: none). The
    #: linear single-track model's yaw moment from the axles' side forces, -(a^2 C_f + b^2 C_r)
    #: r / V, has this form; its side force is left out
    yaw_damping_per_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("mass_kg", "yaw_inertia_kgm2", "length_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise CrashInputError(f"PlanarVehicle.{name}", f"must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.width_m) and self.width_m >= 0.0):
            raise CrashInputError("PlanarVehicle.width_m", f"must be >= 0, got {self.width_m!r}")
        if not (0.0 <= self.cg_to_front_m <= self.length_m):
            raise CrashInputError(
                "PlanarVehicle.cg_to_front_m",
                f"must lie in [0, length_m], got {self.cg_to_front_m!r}",
            )
        if not (math.isfinite(self.rear_stiffness_ratio) and self.rear_stiffness_ratio > 0.0):
            raise CrashInputError("PlanarVehicle.rear_stiffness_ratio",
                                  f"must be finite and > 0, got {self.rear_stiffness_ratio!r}")
        if not (math.isfinite(self.yaw_damping_per_s) and self.yaw_damping_per_s >= 0.0):
            raise CrashInputError("PlanarVehicle.yaw_damping_per_s",
                                  f"must be finite and >= 0, got {self.yaw_damping_per_s!r}")

    @property
    def front_corner_m(self) -> tuple[float, float]:
        """Struck front corner (x, y) in body axes from the CG (front-left)."""
        return (self.cg_to_front_m, 0.5 * self.width_m)

    @property
    def rear_corner_m(self) -> tuple[float, float]:
        """Struck rear corner (x, y) in body axes from the CG (rear-left: the tail slap)."""
        return (self.cg_to_front_m - self.length_m, 0.5 * self.width_m)


@dataclass(frozen=True, eq=False)
class PlanarContactResult:
    """Simulated planar impact on the caller's time base (seconds from contact)."""

    t_s: NDArray[np.float64]
    ax_cg_mps2: NDArray[np.float64]  # body-frame CG acceleration (accelerometer at the CG)
    ay_cg_mps2: NDArray[np.float64]
    ax_sensor_mps2: NDArray[np.float64] | None  # accelerometer at sensor_position_m
    ay_sensor_mps2: NDArray[np.float64] | None
    yaw_rate_radps: NDArray[np.float64]
    yaw_acc_radps2: NDArray[np.float64]
    yaw_rad: NDArray[np.float64]  # heading from global X
    vx_body_mps: NDArray[np.float64]
    vy_body_mps: NDArray[np.float64]
    x_global_m: NDArray[np.float64]
    y_global_m: NDArray[np.float64]
    vx_global_mps: NDArray[np.float64]
    vy_global_mps: NDArray[np.float64]
    penetration_front_m: NDArray[np.float64]  # d of the front corner (negative: clear)
    penetration_rear_m: NDArray[np.float64]
    normal_force_front_n: NDArray[np.float64]
    normal_force_rear_n: NDArray[np.float64]
    friction_force_front_n: NDArray[np.float64]  # along global X, on the car
    friction_force_rear_n: NDArray[np.float64]
    max_penetration_m: float  # front corner
    t_max_penetration_s: float
    separation_time_s: float  # last instant a corner pushes; nan if still in contact at the end
    exit_speed_mps: float  # |v| after separation (nan if not separated in the window)
    exit_angle_deg: float  # atan2(v_Y, v_X): negative = moving away from the barrier
    n_steps: int


def _hermite(t0: float, t1: float, y0: float, y1: float, d0: float, d1: float, t: float) -> float:
    h = t1 - t0
    s = (t - t0) / h
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * d0
            + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * d1)


def simulate_planar_contact(
    vehicle: PlanarVehicle,
    speed_mps: float,
    impact_angle_deg: float,
    k_n_per_m: float,
    c_ns_per_m: float,
    t_s: ArrayLike,
    *,
    friction_mu: float = 0.0,
    friction_speed_mps: float = 0.05,
    force_law_factory: ForceLawFactory | None = None,
    sensor_position_m: tuple[float, float] | None = None,
    step_s: float = MAX_STEP_S,
) -> PlanarContactResult:
    """Simulate the impact and sample it at ``t_s`` (s from contact, strictly increasing).

    ``force_law_factory(k, c)`` builds each corner's normal force law (default
    :func:`kelvin_force_law`): the front corner gets (k, c), the rear one (q k, q c) with q the
    vehicle's ``rear_stiffness_ratio``. ``friction_mu`` > 0 adds
    Coulomb friction along the face, regularised with ``tanh(v / friction_speed_mps)``.
    ``sensor_position_m`` (x_s, y_s) in body axes from the CG adds the sensor accelerations.
    """
    t_out = np.asarray(t_s, dtype=np.float64)
    if t_out.ndim != 1 or t_out.size < 2 or not np.all(np.diff(t_out) > 0):
        raise CrashInputError("simulate_planar_contact.t_s", "need >= 2 strictly increasing times")
    if not (math.isfinite(speed_mps) and speed_mps > 0.0):
        raise CrashInputError("simulate_planar_contact.speed_mps", f"must be > 0, got {speed_mps}")
    if not (0.0 < impact_angle_deg <= 90.0):
        raise CrashInputError(
            "simulate_planar_contact.impact_angle_deg",
            f"must be in (0, 90], got {impact_angle_deg}",
        )
    if not (k_n_per_m >= 0.0 and c_ns_per_m >= 0.0 and k_n_per_m + c_ns_per_m > 0.0):
        raise CrashInputError("simulate_planar_contact", "k, c must be >= 0 and not both zero")
    h_max = min(float(step_s), LIMIT_STEP_S)
    factory = force_law_factory or kelvin_force_law
    q = float(vehicle.rear_stiffness_ratio)
    laws = (factory(k_n_per_m, c_ns_per_m), factory(q * k_n_per_m, q * c_ns_per_m))
    m, iz = float(vehicle.mass_kg), float(vehicle.yaw_inertia_kgm2)
    (xf, yf), (xr, yr) = vehicle.front_corner_m, vehicle.rear_corner_m
    corners = ((xf, yf), (xr, yr))
    mu, v_reg = float(friction_mu), float(friction_speed_mps)

    psi0 = math.radians(impact_angle_deg)
    c0, s0 = math.cos(psi0), math.sin(psi0)
    state0 = [-(xf * c0 - yf * s0), -(xf * s0 + yf * c0), psi0, speed_mps * c0, speed_mps * s0, 0.0]

    t_end = float(t_out[-1])
    lib = kernel("planar")
    yd = float(vehicle.yaw_damping_per_s)
    nm = (nat.native_model(lib, laws, (m, iz, xf, yf, xr, yr, mu, v_reg, yd))
          if lib is not None else None)
    rows = None
    if nm is not None:
        table, n_steps = nat.nodes_native(nm, state0, corners, h_max, t_end,
                                          _reentry_time if yd == 0.0 else None)
        tn, sn = table[:, nat.NODE_T], table[:, nat.NODE_ST:nat.NODE_F]
        fa, dmn = table[:, nat.NODE_F:nat.NODE_DM], table[:, nat.NODE_DM:]
        if tn.size >= 2:
            rows = nat.outputs_native(nm, table, t_out, mu)
    else:
        tn, sn, fa, dmn, n_steps = _nodes_python(
            laws, m, iz, corners, mu, v_reg, state0, h_max, t_end, yd)
    return _sample(t_out, tn, sn, fa, dmn, vehicle, laws, rows, mu, v_reg, sensor_position_m,
                   n_steps)


def _nodes_python(
    laws: tuple[ForceLaw, ForceLaw],
    m: float,
    iz: float,
    corners: tuple[tuple[float, float], tuple[float, float]],
    mu: float,
    v_reg: float,
    state0: list[float],
    h_max: float,
    t_end: float,
    yd: float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
           NDArray[np.float64], int]:
    """The step nodes (t, state, rhs, (d_max front, rear)) and the step count: the reference.
    ``yd``: the yaw damping 1/tau; with it the free flight is stepped too (no closed form)."""
    (xf, yf), (xr, yr) = corners
    law_f, law_r = laws

    def rhs(Y: float, psi: float, vX: float, vY: float, r: float, dmf: float, dmr: float
            ) -> tuple[float, float, float, float, float, float, float]:
        """(a_X, a_Y, r', d_front, d'_front, d_rear, d'_rear) of a state (X does not enter)."""
        s, c = math.sin(psi), math.cos(psi)
        FX = FY = M = 0.0
        rX, rY = xf * c - yf * s, xf * s + yf * c
        d1, dd1 = Y + rY, vY + r * rX
        if d1 > -_D_EPS_M:
            N = law_f(d1, dd1, dmf if dmf > d1 else d1)
            if N > 0.0:
                FY -= N
                M -= rX * N
                if mu:
                    T = -mu * N * math.tanh((vX - r * rY) / v_reg)
                    FX += T
                    M += Y * T
        rX, rY = xr * c - yr * s, xr * s + yr * c
        d2, dd2 = Y + rY, vY + r * rX
        if d2 > -_D_EPS_M:
            N = law_r(d2, dd2, dmr if dmr > d2 else d2)
            if N > 0.0:
                FY -= N
                M -= rX * N
                if mu:
                    T = -mu * N * math.tanh((vX - r * rY) / v_reg)
                    FX += T
                    M += Y * T
        return FX / m, FY / m, M / iz - yd * r, d1, dd1, d2, dd2

    def rk4(st: tuple[float, ...], f0: tuple[float, ...], h: float, dmf: float, dmr: float
            ) -> tuple[float, ...]:
        X, Y, psi, vX, vY, r = st
        a1X, a1Y, a1r = f0[0], f0[1], f0[2]
        hh = 0.5 * h
        a2X, a2Y, a2r = rhs(Y + hh * vY, psi + hh * r, vX + hh * a1X, vY + hh * a1Y,
                            r + hh * a1r, dmf, dmr)[:3]
        v2X, v2Y, r2 = vX + hh * a1X, vY + hh * a1Y, r + hh * a1r
        a3X, a3Y, a3r = rhs(Y + hh * v2Y, psi + hh * r2, vX + hh * a2X, vY + hh * a2Y,
                            r + hh * a2r, dmf, dmr)[:3]
        v3X, v3Y, r3 = vX + hh * a2X, vY + hh * a2Y, r + hh * a2r
        v4X, v4Y, r4 = vX + h * a3X, vY + h * a3Y, r + h * a3r
        a4X, a4Y, a4r = rhs(Y + h * v3Y, psi + h * r3, v4X, v4Y, r4, dmf, dmr)[:3]
        h6 = h / 6.0
        return (
            X + h6 * (vX + 2.0 * (v2X + v3X) + v4X),
            Y + h6 * (vY + 2.0 * (v2Y + v3Y) + v4Y),
            psi + h6 * (r + 2.0 * (r2 + r3) + r4),
            vX + h6 * (a1X + 2.0 * (a2X + a3X) + a4X),
            vY + h6 * (a1Y + 2.0 * (a2Y + a3Y) + a4Y),
            r + h6 * (a1r + 2.0 * (a2r + a3r) + a4r),
        )

    def ev(st: tuple[float, ...], dmf: float, dmr: float) -> tuple[float, ...]:
        return rhs(st[1], st[2], st[3], st[4], st[5], dmf, dmr)

    st = tuple(state0)
    dmf = dmr = 0.0
    f0 = ev(st, dmf, dmr)
    t = 0.0
    times, states, derivs, dmaxs = [t], [st], [f0], [(dmf, dmr)]
    n_steps = 0
    free_flight_checked = False
    while t < t_end:
        h = min(h_max, t_end - t)
        new = rk4(st, f0, h, dmf, dmr)
        f1 = ev(new, dmf, dmr)
        # a corner entering contact inside the step: split the step at the entry instant
        for i in (3, 5):
            if f0[i] < -_D_EPS_M and f1[i] > -_D_EPS_M:
                lo, hi = 0.0, h
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    if _hermite(0.0, h, f0[i], f1[i], f0[i + 1], f1[i + 1], mid) < 0.0:
                        lo = mid
                    else:
                        hi = mid
                if hi < h:
                    h = hi
                    new = rk4(st, f0, h, dmf, dmr)
                    f1 = ev(new, dmf, dmr)
        n_steps += 1
        t += h
        st = new
        if f1[3] > dmf or f1[5] > dmr:
            dmf, dmr = max(dmf, f1[3]), max(dmr, f1[5])
            f1 = ev(st, dmf, dmr)
        f0 = f1
        times.append(t)
        states.append(st)
        derivs.append(f0)
        dmaxs.append((dmf, dmr))
        in_contact = f0[1] != 0.0 or f0[3] > -_D_EPS_M or f0[5] > -_D_EPS_M
        if in_contact:
            free_flight_checked = False
        elif not free_flight_checked and t < t_end and yd == 0.0:
            free_flight_checked = True
            t_next = _reentry_time(st, corners, t, t_end, h_max)
            if t_next is None:
                t_next = t_end
            if t_next - t > h_max:
                # uniform motion in closed form up to the end or just before a re-entry
                dt = t_next - t
                st = (st[0] + st[3] * dt, st[1] + st[4] * dt, st[2] + st[5] * dt,
                      st[3], st[4], st[5])
                t = t_next
                f0 = ev(st, dmf, dmr)
                times.append(t)
                states.append(st)
                derivs.append(f0)
                dmaxs.append((dmf, dmr))

    return np.array(times), np.array(states), np.array(derivs), np.array(dmaxs), n_steps


def _reentry_time(
    st: list[float], corners: tuple[tuple[float, float], ...], t: float, t_end: float, h: float
) -> float | None:
    """First time (minus one step) at which uniform motion brings a corner back to the face."""
    n = int(math.ceil((t_end - t) / h)) + 1
    tau = np.linspace(0.0, t_end - t, max(n, 2))
    psi = st[2] + st[5] * tau
    s, c = np.sin(psi), np.cos(psi)
    Y = st[1] + st[4] * tau
    first = None
    for x, y in corners:
        hit = np.flatnonzero(Y + x * s + y * c > -_D_EPS_M)
        if hit.size:
            i = int(hit[0])
            first = i if first is None else min(first, i)
    if first is None:
        return None
    return t + max(float(tau[max(first - 1, 0)]), 0.0)


def _corner_forces(
    law: ForceLaw,
    d: NDArray[np.float64],
    dd: NDArray[np.float64],
    dmax: NDArray[np.float64],
) -> NDArray[np.float64]:
    active = d > -_D_EPS_M
    out = np.zeros_like(d)
    kc = getattr(law, "kelvin_kc", None)
    if kc is not None:
        out[active] = np.maximum(0.0, kc[0] * d[active] + kc[1] * dd[active])
        return out
    for i in np.flatnonzero(active):  # general laws are scalar callables
        out[i] = law(float(d[i]), float(dd[i]), float(max(dmax[i], d[i])))
    return out


def _interpolate(
    t_out: NDArray[np.float64],
    tn: NDArray[np.float64],
    sn: NDArray[np.float64],
    fa: NDArray[np.float64],
    dmn: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """State rows (X, Y, psi, vX, vY, r) and d_max rows at ``t_out``: the reference."""
    fn = np.column_stack([sn[:, 3:6], fa[:, 0:3]])  # time derivative of the state
    n = t_out.size
    st = np.empty((n, 6))
    dm = np.zeros((n, 2))
    pre = t_out < 0.0
    if np.any(pre):  # uniform motion before contact
        tp = t_out[pre]
        st[pre] = sn[0]
        st[pre, 0] += sn[0, 3] * tp
        st[pre, 1] += sn[0, 4] * tp
    post = ~pre
    tq = np.minimum(t_out[post], tn[-1])
    i = np.clip(np.searchsorted(tn, tq, side="right") - 1, 0, tn.size - 2)
    h = tn[i + 1] - tn[i]
    s = ((tq - tn[i]) / h)[:, None]
    h = h[:, None]
    s2, s3 = s * s, s * s * s
    st[post] = ((2 * s3 - 3 * s2 + 1) * sn[i] + (s3 - 2 * s2 + s) * h * fn[i]
                + (-2 * s3 + 3 * s2) * sn[i + 1] + (s3 - s2) * h * fn[i + 1])
    dm[post] = dmn[i]
    # contiguous rows: the ufuncs after see the memory layout of the compiled path
    return np.ascontiguousarray(st.T), np.ascontiguousarray(dm.T)


def _sample(
    t_out: NDArray[np.float64],
    tn: NDArray[np.float64],
    sn: NDArray[np.float64],
    fa: NDArray[np.float64],
    dmn: NDArray[np.float64],
    vehicle: PlanarVehicle,
    laws: tuple[ForceLaw, ForceLaw],
    rows: NDArray[np.float64] | None,
    mu: float,
    v_reg: float,
    sensor: tuple[float, float] | None,
    n_steps: int,
) -> PlanarContactResult:
    """The outputs at ``t_out`` from the step nodes; ``rows``: the compiled output stage
    (``planar_contact_native.outputs_native``), None: compute it here (the reference)."""
    n = t_out.size
    m, iz = vehicle.mass_kg, vehicle.yaw_inertia_kgm2
    if rows is not None:
        X, Y, psi, vX, vY, r = rows[0:6]
        c, sn_ = rows[8], rows[9]
        pens, normals, frictions = list(rows[10:12]), list(rows[12:14]), list(rows[16:18])
        ax_b, ay_b, rdot, vx_b, vy_b = rows[18:23]
    else:
        cols, dm = _interpolate(t_out, tn, sn, fa, dmn)
        X, Y, psi, vX, vY, r = cols
        c, sn_ = np.cos(psi), np.sin(psi)
        FX = np.zeros(n)
        FY = np.zeros(n)
        M = np.zeros(n)
        pens, normals, frictions = [], [], []
        for (x, y), law, j in zip(
            (vehicle.front_corner_m, vehicle.rear_corner_m), laws, (0, 1), strict=True
        ):
            rX, rY = x * c - y * sn_, x * sn_ + y * c
            d = Y + rY
            dd = vY + r * rX
            N = _corner_forces(law, d, dd, dm[j])
            T = -mu * N * np.tanh((vX - r * rY) / v_reg) if mu else np.zeros(n)
            FY -= N
            FX += T
            M += -rX * N + Y * T
            pens.append(d)
            normals.append(N)
            frictions.append(T)
        aX, aY, rdot = FX / m, FY / m, M / iz - vehicle.yaw_damping_per_s * r
        ax_b, ay_b = c * aX + sn_ * aY, -sn_ * aX + c * aY
        vx_b, vy_b = c * vX + sn_ * vY, -sn_ * vX + c * vY
    ax_s = ay_s = None
    if sensor is not None:
        zeros = np.zeros(n)
        a_cg = np.column_stack([ax_b, ay_b, zeros])
        w = np.column_stack([zeros, zeros, r])
        al = np.column_stack([zeros, zeros, rdot])
        # lever_arm_correction maps sensor -> CG with r_sensor; with -r_sensor it maps CG -> sensor
        a_s = lever_arm_correction(a_cg, w, al, (-float(sensor[0]), -float(sensor[1]), 0.0))
        ax_s, ay_s = a_s[:, 0].copy(), a_s[:, 1].copy()

    # events from the step nodes (exact state there), refined on the Hermite interpolant
    sf, cf = np.sin(sn[:, 2]), np.cos(sn[:, 2])
    xf, yf = vehicle.front_corner_m
    xr, yr = vehicle.rear_corner_m
    d_f = sn[:, 1] + xf * sf + yf * cf
    dd_f = sn[:, 4] + sn[:, 5] * (xf * cf - yf * sf)
    d_r = sn[:, 1] + xr * sf + yr * cf
    pushing = (fa[:, 1] != 0.0)  # the normal forces' sum is not zero
    k_max = int(np.argmax(d_f))
    t_max, d_max = float(tn[k_max]), float(d_f[k_max])
    for a_, b_ in ((k_max - 1, k_max), (k_max, k_max + 1)):
        if 0 <= a_ and b_ < tn.size and dd_f[a_] > 0.0 >= dd_f[b_]:
            lam = dd_f[a_] / (dd_f[a_] - dd_f[b_])
            tt = float(tn[a_] + lam * (tn[b_] - tn[a_]))
            dv = _hermite(tn[a_], tn[b_], d_f[a_], d_f[b_], dd_f[a_], dd_f[b_], tt)
            if dv >= d_max:
                t_max, d_max = tt, dv
    sep = float("nan")
    exit_speed = exit_angle = float("nan")
    last_push = np.flatnonzero(pushing)
    if last_push.size and last_push[-1] < tn.size - 1 and d_f[-1] < 0.0 and d_r[-1] < 0.0:
        sep = float(tn[last_push[-1] + 1])
        vxe, vye = float(sn[-1, 3]), float(sn[-1, 4])
        exit_speed = math.hypot(vxe, vye)
        exit_angle = math.degrees(math.atan2(vye, vxe))
    return PlanarContactResult(
        t_s=t_out.copy(),
        ax_cg_mps2=ax_b,
        ay_cg_mps2=ay_b,
        ax_sensor_mps2=ax_s,
        ay_sensor_mps2=ay_s,
        yaw_rate_radps=r.copy(),
        yaw_acc_radps2=rdot,
        yaw_rad=psi.copy(),
        vx_body_mps=vx_b,
        vy_body_mps=vy_b,
        x_global_m=X.copy(),
        y_global_m=Y.copy(),
        vx_global_mps=vX.copy(),
        vy_global_mps=vY.copy(),
        penetration_front_m=pens[0],
        penetration_rear_m=pens[1],
        normal_force_front_n=normals[0],
        normal_force_rear_n=normals[1],
        friction_force_front_n=frictions[0],
        friction_force_rear_n=frictions[1],
        max_penetration_m=d_max,
        t_max_penetration_s=t_max,
        separation_time_s=sep,
        exit_speed_mps=exit_speed,
        exit_angle_deg=exit_angle,
        n_steps=n_steps,
    )
