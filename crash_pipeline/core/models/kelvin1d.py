"""1D Kelvin model (seed Eq. 5.14/5.22 with psi = 0): closed form, characteristics, simulation.

    m x'' = -F,   F = k x + c x'   while in contact,   x(0) = 0, x'(0) = v0.

The barrier can only push: contact lasts while F > 0 (compressive). When F would turn tensile the
vehicle separates and flies free (a = 0, v = const). The seed's Simulink model keeps the linear
spring attached for all time (it would pull the car back); ``unilateral=False`` gives that.
With the cut the model is piecewise linear, so ``Kelvin1D.simulate`` uses the exact
discretisation of the linear contact phase, s[n+1] = expm(A h) s[n] with s = [x, v], and finds
the separation instant (and the instant of maximum crush) inside the step by root finding on
F(tau) = [k, c] expm(A tau) s[n]; the result is therefore exact to rounding at any step size
(the stepping itself lives in :mod:`.stepper`). ``kelvin_closed_form`` is an independent
analytic path for checks (docs/method.md):

    omega = sqrt(k/m), zeta = c / (2 m omega), u(zeta) = arccos(zeta) / sqrt(1 - zeta^2)
    t_m = u / omega,  C_m = (v0/omega) exp(-zeta u),
    separation (F = 0, i.e. x'' = 0) at t_sep = 2 t_m, v_sep = -v0 exp(-2 zeta u),

where u continues analytically to arccosh(zeta)/sqrt(zeta^2 - 1) for zeta > 1 (overdamped) and
u = 1 at critical damping. (The seed's restitution at the end of the half cycle,
exp(-pi zeta/sqrt(1 - zeta^2)), is lower: 2 arccos(zeta) <= pi.)

Sign conventions as in the package docstring: crush positive while crushing, velocity
forward-positive from v0, free flight before contact (t < 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from crash_pipeline.core.models._inputs import as_time, check_param
from crash_pipeline.core.models.stepper import KelvinStepper

__all__ = [
    "Kelvin1D",
    "KelvinCharacteristics",
    "ModelResponse",
    "damping_ratio",
    "kelvin_characteristics",
    "kelvin_closed_form",
    "natural_frequency_rad_s",
]


def natural_frequency_rad_s(k: float, m: float) -> float:
    """Undamped natural frequency omega_n = sqrt(k/m) [rad/s] (k in N/m or N m/rad)."""
    return math.sqrt(k / m)


def damping_ratio(k: float, c: float, m: float) -> float:
    """Damping ratio zeta = c / (2 sqrt(k m)); inf for a pure damper (k = 0, c > 0)."""
    if k <= 0.0:
        return math.inf if c > 0.0 else 0.0
    return c / (2.0 * math.sqrt(k * m))


def _u_of_zeta(zeta: float) -> float:
    """u(zeta) = arccos(zeta)/sqrt(1 - zeta^2), analytically continued past zeta = 1.

    omega * t_m = u; near zeta = 1 the series 1 + (1 - zeta)/3 avoids 0/0.
    """
    if abs(zeta - 1.0) < 1e-7:
        return 1.0 + (1.0 - zeta) / 3.0
    if zeta < 1.0:
        return math.acos(zeta) / math.sqrt(1.0 - zeta * zeta)
    return math.acosh(zeta) / math.sqrt(zeta * zeta - 1.0)


@dataclass(frozen=True)
class KelvinCharacteristics:
    """Analytic landmarks of the Kelvin response to x(0) = 0, x'(0) = v0 (docs/method.md)."""

    omega_n_rad_s: float
    damping_ratio: float
    omega_d_rad_s: float           # 0 when critically or over-damped
    t_max_crush_s: float           # inf for a pure damper
    max_crush_m: float
    t_separation_s: float          # F = 0; = 2 t_m; inf if it never separates
    separation_velocity_mps: float  # signed (negative = rebound); nan if no separation
    restitution_force_zero: float   # -v_sep/v0 = exp(-2 zeta u)
    restitution_half_cycle: float   # exp(-pi zeta / sqrt(1 - zeta^2)); 0 if zeta >= 1
    initial_accel_mps2: float       # -c v0 / m: the model jumps at contact


def kelvin_characteristics(k_n_per_m: float, c_ns_per_m: float, mass_kg: float,
                           v0_mps: float) -> KelvinCharacteristics:
    """Closed-form t_m, C_m, separation of the Kelvin model (docs/method.md; seed Eq. 5.14)."""
    k, c, m, v0 = float(k_n_per_m), float(c_ns_per_m), float(mass_kg), float(v0_mps)
    a0 = -c * v0 / m
    if k == 0.0:
        # pure damper: creeps towards v0 m / c, never stops in finite time, never separates
        c_m = v0 * m / c if c > 0.0 else math.inf
        return KelvinCharacteristics(0.0, damping_ratio(k, c, m), 0.0, math.inf, c_m, math.inf,
                                     math.nan, 0.0, 0.0, a0)
    w = math.sqrt(k / m)
    z = c / (2.0 * m * w)
    u = _u_of_zeta(z)
    wd = w * math.sqrt(1.0 - z * z) if z < 1.0 else 0.0
    e_half = math.exp(-math.pi * z / math.sqrt(1.0 - z * z)) if z < 1.0 else 0.0
    e_f = math.exp(-2.0 * z * u)
    return KelvinCharacteristics(
        omega_n_rad_s=w, damping_ratio=z, omega_d_rad_s=wd, t_max_crush_s=u / w,
        max_crush_m=(v0 / w) * math.exp(-z * u), t_separation_s=2.0 * u / w,
        separation_velocity_mps=-v0 * e_f, restitution_force_zero=e_f,
        restitution_half_cycle=e_half, initial_accel_mps2=a0)


def _free_state(t: np.ndarray, k: float, c: float, m: float, v0: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Analytic x(t), v(t) of m x'' + c x' + k x = 0, x(0) = 0, x'(0) = v0 (t >= 0)."""
    if k == 0.0:
        if c == 0.0:
            return v0 * t, np.full_like(t, v0)
        beta = c / m
        return -v0 / beta * np.expm1(-beta * t), v0 * np.exp(-beta * t)
    w = math.sqrt(k / m)
    z = c / (2.0 * m * w)
    sig = z * w
    if abs(z - 1.0) < 1e-9:
        e = np.exp(-w * t)
        return v0 * t * e, v0 * e * (1.0 - w * t)
    if z < 1.0:
        wd = w * math.sqrt(1.0 - z * z)
        e = np.exp(-sig * t)
        s, co = np.sin(wd * t), np.cos(wd * t)
        return v0 / wd * e * s, v0 * e * (co - sig / wd * s)
    g = w * math.sqrt(z * z - 1.0)
    r1, r2 = -sig + g, -sig - g
    e1, e2 = np.exp(r1 * t), np.exp(r2 * t)
    return v0 * (e1 - e2) / (2.0 * g), v0 * (r1 * e1 - r2 * e2) / (2.0 * g)


@dataclass(frozen=True)
class ModelResponse:
    """Response of a 1D Kelvin model on a given time base (SI units, see the package docstring)."""

    t_s: np.ndarray
    accel_mps2: np.ndarray
    velocity_mps: np.ndarray
    crush_m: np.ndarray
    force_n: np.ndarray              # barrier force magnitude, compressive positive; 0 if free
    in_contact: np.ndarray           # bool
    max_crush_m: float               # at the exact instant (nan if not reached in the span)
    t_max_crush_s: float
    t_separation_s: float            # nan if no separation within the span
    separation_velocity_mps: float   # signed; nan if no separation within the span


class _Trajectory:
    """Analytic Kelvin trajectory with the unilateral cut; callable at any times (vectorised)."""

    def __init__(self, k: float, c: float, m: float, v0: float, unilateral: bool) -> None:
        self.k, self.c, self.m, self.v0 = k, c, m, v0
        self.ch = kelvin_characteristics(k, c, m, v0)
        self.active = (k > 0.0 or c > 0.0) and v0 > 0.0
        self.t_sep = self.ch.t_separation_s if (unilateral and self.active) else math.inf
        if math.isfinite(self.t_sep):
            xs, vs = _free_state(np.array([self.t_sep]), k, c, m, v0)
            self.x_sep, self.v_sep = float(xs[0]), float(vs[0])
        else:
            self.x_sep = self.v_sep = math.nan

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        x = np.where(t >= 0.0, self.v0 * t, 0.0)   # no crush before contact
        v = np.full_like(t, self.v0)
        f = np.zeros_like(t)
        if not self.active:
            return x, v, f, np.zeros(t.shape, bool)
        con = (t >= 0.0) & (t < self.t_sep)
        xc, vc = _free_state(t[con], self.k, self.c, self.m, self.v0)
        x[con], v[con] = xc, vc
        f[con] = self.k * xc + self.c * vc
        post = t >= self.t_sep
        x[post] = self.x_sep + self.v_sep * (t[post] - self.t_sep)
        v[post] = self.v_sep
        return x, v, f, con

    def force(self, t: float) -> float:
        """Contact force magnitude at one instant (fast scalar path for the ODE right-hand side)."""
        if not self.active or t < 0.0 or t >= self.t_sep:
            return 0.0
        x, v = _free_state(t, self.k, self.c, self.m, self.v0)  # type: ignore[arg-type]
        return float(self.k * x + self.c * v)


def kelvin_closed_form(t_s: np.ndarray, k_n_per_m: float, c_ns_per_m: float, mass_kg: float,
                       v0_mps: float, *, unilateral: bool = True) -> ModelResponse:
    """Analytic Kelvin response with separation at F = 0 (check path for ``Kelvin1D.simulate``).

    Uses the closed form of docs/method.md (under-, critically and over-damped cases) and the
    analytic separation instant t_sep = 2 t_m; see the module docstring.
    """
    model = Kelvin1D(k_n_per_m, c_ns_per_m, mass_kg, unilateral=unilateral)
    t = as_time(t_s, "kelvin_closed_form")
    tr = _Trajectory(model.k_n_per_m, model.c_ns_per_m, model.mass_kg,
                     check_param(v0_mps, "v0_mps", "kelvin_closed_form", positive=True),
                     unilateral)
    x, v, f, con = tr(t)
    ch = tr.ch
    in_span = t[0] <= ch.t_max_crush_s <= t[-1]
    sep_in = t[0] <= tr.t_sep <= t[-1]
    return ModelResponse(
        t_s=t, accel_mps2=-f / model.mass_kg, velocity_mps=v, crush_m=x, force_n=f,
        in_contact=con,
        max_crush_m=ch.max_crush_m if in_span else math.nan,
        t_max_crush_s=ch.t_max_crush_s if in_span else math.nan,
        t_separation_s=tr.t_sep if sep_in else math.nan,
        separation_velocity_mps=tr.v_sep if sep_in else math.nan)


class Kelvin1D:
    """1D Kelvin model m x'' + c x' + k x = 0 against a rigid barrier (seed Eq. 5.14, 5.22).

    Parameters: ``k_n_per_m`` (N/m), ``c_ns_per_m`` (N s/m), ``mass_kg``; ``unilateral`` (default)
    lets the vehicle separate when the contact force would become tensile.
    """

    def __init__(self, k_n_per_m: float, c_ns_per_m: float, mass_kg: float, *,
                 unilateral: bool = True) -> None:
        self.k_n_per_m = check_param(k_n_per_m, "k_n_per_m", "Kelvin1D")
        self.c_ns_per_m = check_param(c_ns_per_m, "c_ns_per_m", "Kelvin1D")
        self.mass_kg = check_param(mass_kg, "mass_kg", "Kelvin1D", positive=True)
        self.unilateral = bool(unilateral)
        k, c, m = self.k_n_per_m, self.c_ns_per_m, self.mass_kg
        self._A = np.array([[0.0, 1.0], [-k / m, -c / m]])
        # Largest |eigenvalue|: sub-steps no longer than 0.5/|lambda| keep F(t) and v(t)
        # monotonic enough inside a step that a sign change brackets the first root.
        lam = np.abs(np.linalg.eigvals(self._A)).max()
        self._h_max = 0.5 / lam if lam > 0.0 else math.inf
        self._phi_cache: dict[float, tuple[float, float, float, float]] = {}
        self._last_h, self._last_phi = math.nan, (1.0, 0.0, 0.0, 1.0)

    # -- parameters ----------------------------------------------------------------------------
    @property
    def parameters(self) -> dict[str, float]:
        """Parameter dict with SI names."""
        return {"k_n_per_m": self.k_n_per_m, "c_ns_per_m": self.c_ns_per_m,
                "mass_kg": self.mass_kg}

    @property
    def natural_frequency_rad_s(self) -> float:
        """omega_n = sqrt(k/m)."""
        return natural_frequency_rad_s(self.k_n_per_m, self.mass_kg)

    @property
    def natural_frequency_hz(self) -> float:
        """omega_n / (2 pi)."""
        return self.natural_frequency_rad_s / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """zeta = c / (2 sqrt(k m))."""
        return damping_ratio(self.k_n_per_m, self.c_ns_per_m, self.mass_kg)

    def characteristics(self, v0_mps: float) -> KelvinCharacteristics:
        """Analytic max crush, its time, separation instant and speed for impact speed v0."""
        return kelvin_characteristics(self.k_n_per_m, self.c_ns_per_m, self.mass_kg, v0_mps)

    def closed_form(self, t_s: np.ndarray, v0_mps: float) -> ModelResponse:
        """Analytic response (independent check path), see ``kelvin_closed_form``."""
        return kelvin_closed_form(t_s, self.k_n_per_m, self.c_ns_per_m, self.mass_kg, v0_mps,
                                  unilateral=self.unilateral)

    # -- exact discretisation ------------------------------------------------------------------
    def _phi(self, h: float) -> tuple[float, float, float, float]:
        if h == self._last_h:
            return self._last_phi
        key = round(h, 13)  # sample clocks jitter by ulps; 1e-13 s is far below any effect
        p = self._phi_cache.get(key)
        if p is None:
            P = expm(self._A * h)
            p = (float(P[0, 0]), float(P[0, 1]), float(P[1, 0]), float(P[1, 1]))
            if len(self._phi_cache) < 4096:
                self._phi_cache[key] = p
        self._last_h, self._last_phi = h, p
        return p

    def _state_after(self, tau: float, x: float, v: float) -> tuple[float, float]:
        P = expm(self._A * tau)
        return float(P[0, 0] * x + P[0, 1] * v), float(P[1, 0] * x + P[1, 1] * v)

    def _root_in_step(self, fun, h: float) -> float:
        # the caller saw the sign change on the stepped states; the in-step solution can miss
        # it by rounding when the root lies at an end of the step (the compiled stepper's
        # state there is not expm's to the last bit): then that end is the root
        f_h = fun(h)
        if f_h == 0.0:
            return h
        f_0 = fun(0.0)
        if f_0 == 0.0 or (f_0 > 0.0) == (f_h > 0.0):
            return 0.0 if abs(f_0) <= abs(f_h) else h
        return brentq(fun, 0.0, h, xtol=1e-15, rtol=4.0 * np.finfo(float).eps, maxiter=200)

    def simulate(self, t_s: np.ndarray, v0_mps: float) -> ModelResponse:
        """Simulate on the given time base (t = 0 at contact) by exact discretisation.

        Contact phase: s[n+1] = expm(A h) s[n], A = [[0, 1], [-k/m, -c/m]]. The separation
        instant (F = k x + c v reaches 0) and the instant of maximum crush (v = 0) are found
        inside the step by Brent's method on the exact in-step solution, so nothing depends on
        the step size. After separation: free flight at the separation velocity.
        """
        t = as_time(t_s, "Kelvin1D.simulate")
        v0 = check_param(v0_mps, "v0_mps", "Kelvin1D.simulate", positive=True)
        stepper = KelvinStepper(self, v0)
        x, v, f, con = stepper.advance(t)
        return ModelResponse(t_s=t, accel_mps2=-f / self.mass_kg, velocity_mps=v, crush_m=x,
                             force_n=f, in_contact=con, max_crush_m=stepper.max_crush_m,
                             t_max_crush_s=stepper.t_max_crush_s,
                             t_separation_s=stepper.t_separation_s,
                             separation_velocity_mps=stepper.separation_velocity_mps)
