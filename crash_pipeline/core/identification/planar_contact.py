"""Output-error identification of the planar contact model's (k, c) from an oblique-impact record.

Residuals: model minus measurement of the body-frame CG accelerations a_x, a_y and the yaw rate
r over the fit window, each channel divided by its own scale (the RMS of the measured channel in
the window, or a given noise level). The model's accelerations pass through the caller's
``filter`` first (the measurement is usually CFC-60 filtered), so both are compared alike.
Parameters are searched in log space (k and c stay positive, and a relative step means the same
for both) with bounded ``scipy.optimize.least_squares`` (trust region reflective).

Start guess: the struck corner behaves as a Kelvin element on the effective mass
m_eff = 1 / (1/m + r_X^2 / I_z) (r_X the corner's lever arm about the CG along the barrier), so
the first pulse lasts about a Kelvin half period, T1 ~ pi / omega, giving k0 = m_eff (pi/T1)^2;
the damping starts at zeta0 = 0.1, c0 = 2 zeta0 sqrt(k0 m_eff).

Standard errors: covariance s^2 (J^T J)^-1 of the log parameters, s^2 = sum(res^2) / (N - 2),
mapped to k and c by the delta method. They assume independent residuals: on filtered,
densely sampled records they are optimistic (neighbouring samples are correlated).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from crash_pipeline.core.models.planar_contact import (
    ForceLawFactory,
    PlanarContactResult,
    PlanarVehicle,
    simulate_planar_contact,
)
from crash_pipeline.errors import CrashInputError

__all__ = ["PlanarContactFit", "fit_planar_contact", "planar_start_guess"]

_K_BOUNDS = (1e4, 1e8)  # N/m
_C_BOUNDS = (1.0, 1e6)  # N s/m
_Q_BOUNDS = (0.2, 5.0)  # rear / front element
_IZ_BOUNDS = (0.6, 1.6)  # identified yaw inertia / the vehicle's (an estimate's spread)
_YD_BOUNDS = (0.01, 20.0)  # tyre yaw damping 1/tau, 1/s (0.01: none to speak of)
_MU_BOUNDS = (0.005, 0.8)  # barrier friction as a nuisance (0.005: none to speak of)
#: identified length and CG-to-front distance / the vehicle's (an estimate's spread: cars of
#: one mass differ by about 10 % in length, and their CG sits 38-48 % of it behind the front)
GEOMETRY_BOUNDS = (0.85, 1.15)
_OFFSET_BOUNDS_M = (-0.6, 0.6)  # sensor offset from its stated place (a nuisance)
#: parameters searched in linear, not log, space (they change sign)
_LINEAR = ("sx", "sy")
_CHANNELS = ("ax", "ay", "yaw_rate")


@dataclass(frozen=True, eq=False)
class PlanarContactFit:
    """Result of :func:`fit_planar_contact`."""

    k_n_per_m: float
    c_ns_per_m: float
    k_se_n_per_m: float  # standard error (covariance-based)
    c_se_ns_per_m: float
    start_k_n_per_m: float
    start_c_ns_per_m: float
    rmse: dict[str, float]  # per channel, in the channel's unit (m/s^2, rad/s)
    rmse_start: dict[str, float]
    success: bool
    message: str
    n_simulations: int
    simulation: PlanarContactResult  # best fit, unfiltered, on the fit window
    #: the rear corner's element over the front's (the vehicle's value when not identified)
    rear_stiffness_ratio: float = 1.0
    #: the yaw inertia the fit used (identified with ``fit_yaw_inertia``, else the vehicle's)
    yaw_inertia_kgm2: float = math.nan
    #: the tyres' yaw damping 1/tau the fit used (``fit_yaw_damping``, else the vehicle's)
    yaw_damping_per_s: float = 0.0
    #: the barrier friction the fit used (identified with ``fit_friction``, else the given)
    friction_mu: float = 0.0
    #: the vehicle the fit used (its geometry identified with ``fit_geometry``)
    vehicle: PlanarVehicle | None = None


def _first_pulse_duration_s(t: NDArray[np.float64], a_res: NDArray[np.float64]) -> float:
    """Length of the first contiguous stretch after t = 0 with |a| above 10 % of its peak."""
    after = t >= 0.0
    ta, aa = t[after], a_res[after]
    if aa.size < 3 or not np.any(aa > 0.0):
        raise CrashInputError("fit_planar_contact", "no acceleration pulse after contact")
    above = aa > 0.1 * float(np.max(aa))
    i0 = int(np.argmax(above))
    rest = np.flatnonzero(~above[i0:])
    i1 = i0 + int(rest[0]) if rest.size else aa.size - 1
    return max(float(ta[i1] - ta[0]), 5.0 * float(ta[1] - ta[0]))


def planar_start_guess(
    vehicle: PlanarVehicle,
    impact_angle_deg: float,
    t_s: ArrayLike,
    ax_mps2: ArrayLike,
    ay_mps2: ArrayLike,
) -> tuple[float, float]:
    """Start (k, c) from the first pulse's duration and the struck corner's effective mass."""
    t = np.asarray(t_s, dtype=np.float64)
    a = np.hypot(np.asarray(ax_mps2, dtype=np.float64), np.asarray(ay_mps2, dtype=np.float64))
    duration = _first_pulse_duration_s(t, a)
    psi = math.radians(impact_angle_deg)
    x, y = vehicle.front_corner_m
    r_x = x * math.cos(psi) - y * math.sin(psi)
    m_eff = 1.0 / (1.0 / vehicle.mass_kg + r_x * r_x / vehicle.yaw_inertia_kgm2)
    k0 = m_eff * (math.pi / duration) ** 2
    c0 = 2.0 * 0.1 * math.sqrt(k0 * m_eff)
    return (float(np.clip(k0, *_K_BOUNDS)), float(np.clip(c0, *_C_BOUNDS)))


def fit_planar_contact(
    vehicle: PlanarVehicle,
    speed_mps: float,
    impact_angle_deg: float,
    t_s: ArrayLike,
    ax_mps2: ArrayLike,
    ay_mps2: ArrayLike,
    yaw_rate_radps: ArrayLike | None = None,
    *,
    window_s: tuple[float, float] | None = None,
    noise: dict[str, float] | None = None,
    filter: Callable[[NDArray[np.float64]], NDArray[np.float64]] | None = None,  # noqa: A002
    start: tuple[float, float] | None = None,
    friction_mu: float = 0.0,
    force_law_factory: ForceLawFactory | None = None,
    max_simulations: int = 200,
    fit_rear_ratio: bool = False,
    fit_yaw_inertia: bool = False,
    fit_yaw_damping: bool = False,
    fit_friction: bool = False,
    fit_geometry: bool = False,
    fit_sensor_offset: bool = False,
) -> PlanarContactFit:
    """Fit k, c of :func:`simulate_planar_contact` to measured CG accelerations and yaw rate.

    ``t_s`` is seconds from contact; the channels are body-frame CG accelerations (m/s^2) and
    the yaw rate (rad/s, optional). ``window_s`` (default: the whole record from contact)
    selects the compared samples. ``noise`` maps "ax", "ay", "yaw_rate" to a noise level that
    replaces the channel's RMS as its scale. ``filter`` is applied to the model's whole
    acceleration records (on ``t_s``) before the comparison, as to the measurement.
    ``fit_rear_ratio``: identify the rear corner's element as a multiple q of the front's
    (the tail slap of a car whose tail is softer or stiffer than its front) along with k, c.
    ``fit_yaw_inertia``: identify the yaw inertia too, within 0.6-1.6 x the vehicle's (for an
    inertia estimated from the mass: the record's yaw rate against its lateral force tells it).
    ``fit_yaw_damping``: identify the tyres' yaw damping 1/tau (0.01-20 1/s): the measured
    yaw rate decays between the contacts and after them.
    ``fit_friction``: identify a Coulomb friction coefficient too (replacing ``friction_mu``),
    so that a yaw inertia identified with it does not take up the friction's yaw moment.
    ``fit_geometry``: identify the length and the CG-to-front distance too, each within
    0.85-1.15 x the vehicle's (for a geometry estimated from the mass: where the corners sit
    sets the tail slap's timing and each contact's lever arm).
    ``fit_sensor_offset``: a sensor offset (dx, dy) too, read with the measured yaw rate
    (a_x - r' dy - r^2 dx, a_y + r' dx - r^2 dy; needs ``yaw_rate_radps``), so that an
    identified geometry does not take up a sensor that is off its stated place.
    """
    t = np.asarray(t_s, dtype=np.float64)
    meas = {"ax": np.asarray(ax_mps2, dtype=np.float64),
            "ay": np.asarray(ay_mps2, dtype=np.float64)}
    if yaw_rate_radps is not None:
        meas["yaw_rate"] = np.asarray(yaw_rate_radps, dtype=np.float64)
    for name, arr in meas.items():
        if arr.shape != t.shape or not np.all(np.isfinite(arr)):
            raise CrashInputError(f"fit_planar_contact.{name}", "must be finite and match t_s")
    lo, hi = window_s if window_s is not None else (0.0, float(t[-1]))
    sel = (t >= lo) & (t <= hi)
    if np.count_nonzero(sel) < 10:
        raise CrashInputError("fit_planar_contact.window_s", "fewer than 10 samples in the window")
    channels = [ch for ch in _CHANNELS if ch in meas]
    scale = {}
    for ch in channels:
        s = (noise or {}).get(ch)
        if s is None:
            s = float(np.sqrt(np.mean(meas[ch][sel] ** 2)))
        if not (s > 0.0 and math.isfinite(s)):
            raise CrashInputError(f"fit_planar_contact.{ch}", "channel is zero in the window")
        scale[ch] = s
    k0, c0 = start if start is not None else planar_start_guess(
        vehicle, impact_angle_deg, t, meas["ax"], meas["ay"]
    )
    # the simulation runs on the record's whole time base, so that the filter sees whole records
    names = [n for n, on in (("rear", fit_rear_ratio), ("iz", fit_yaw_inertia),
                             ("yd", fit_yaw_damping), ("mu", fit_friction),
                             ("len", fit_geometry), ("cgf", fit_geometry),
                             ("sx", fit_sensor_offset), ("sy", fit_sensor_offset)) if on]
    if fit_sensor_offset and "yaw_rate" not in meas:
        raise CrashInputError("fit_planar_contact.fit_sensor_offset", "needs the yaw rate")
    if fit_sensor_offset:
        r_meas = meas["yaw_rate"]
        rd_meas = np.gradient(r_meas, t)

    def extras(p: NDArray[np.float64]) -> dict[str, float]:
        return {n: float(v if n in _LINEAR else np.exp(v)) for n, v in zip(names, p[2:],
                                                                           strict=True)}

    def vehicle_of(p: NDArray[np.float64]) -> PlanarVehicle:
        x = extras(p)
        if not x:
            return vehicle
        return dataclasses.replace(
            vehicle, rear_stiffness_ratio=float(x.get("rear", vehicle.rear_stiffness_ratio)),
            yaw_inertia_kgm2=float(x.get("iz", 1.0)) * vehicle.yaw_inertia_kgm2,
            yaw_damping_per_s=float(x.get("yd", vehicle.yaw_damping_per_s)),
            length_m=float(x.get("len", 1.0)) * vehicle.length_m,
            cg_to_front_m=min(float(x.get("cgf", 1.0)) * vehicle.cg_to_front_m,
                              float(x.get("len", 1.0)) * vehicle.length_m))

    t_sim, i_sel = t, sel
    n_sims = [0]

    def model(p: NDArray[np.float64]) -> tuple[dict[str, NDArray[np.float64]], PlanarContactResult]:
        n_sims[0] += 1
        veh = vehicle_of(p)
        mu = float(np.exp(p[2 + names.index("mu")])) if fit_friction else friction_mu
        sim = simulate_planar_contact(
            veh, speed_mps, impact_angle_deg, math.exp(p[0]), math.exp(p[1]), t_sim,
            friction_mu=mu, force_law_factory=force_law_factory,
        )
        ax, ay = sim.ax_cg_mps2, sim.ay_cg_mps2
        if fit_sensor_offset:
            x = extras(p)
            ax = ax - rd_meas * x["sy"] - r_meas * r_meas * x["sx"]
            ay = ay + rd_meas * x["sx"] - r_meas * r_meas * x["sy"]
        if filter is not None:
            ax, ay = filter(ax), filter(ay)
        return {"ax": ax, "ay": ay, "yaw_rate": sim.yaw_rate_radps}, sim

    meas_sim = meas

    def residuals(p: NDArray[np.float64]) -> NDArray[np.float64]:
        out, _ = model(p)
        return np.concatenate(
            [(out[ch][i_sel] - meas_sim[ch][i_sel]) / scale[ch] for ch in channels]
        )

    def rmse_of(p: NDArray[np.float64]) -> tuple[dict[str, float], PlanarContactResult]:
        out, sim = model(p)
        return {ch: float(np.sqrt(np.mean((out[ch][i_sel] - meas_sim[ch][i_sel]) ** 2)))
                for ch in channels}, sim

    extra = ([("rear", _Q_BOUNDS, vehicle.rear_stiffness_ratio)] if fit_rear_ratio else []) + (
        [("iz", _IZ_BOUNDS, 1.0)] if fit_yaw_inertia else []) + (
        [("yd", _YD_BOUNDS, 1.0)] if fit_yaw_damping else []) + (
        [("mu", _MU_BOUNDS, 0.1)] if fit_friction else []) + (
        [("len", GEOMETRY_BOUNDS, 1.0), ("cgf", GEOMETRY_BOUNDS, 1.0)] if fit_geometry else []
    ) + ([("sx", _OFFSET_BOUNDS_M, 0.0), ("sy", _OFFSET_BOUNDS_M, 0.0)] if fit_sensor_offset
         else [])

    def to_search(values: list[float], which: list[str]) -> NDArray[np.float64]:
        return np.array([v if n in _LINEAR else math.log(v) for n, v in zip(which, values,
                                                                            strict=True)])

    which = ["k", "c"] + [n for n, _, _ in extra]
    lb = to_search([_K_BOUNDS[0], _C_BOUNDS[0]] + [b[0] for _, b, _ in extra], which)
    ub = to_search([_K_BOUNDS[1], _C_BOUNDS[1]] + [b[1] for _, b, _ in extra], which)
    p0 = np.clip(to_search([k0, c0] + [v for _, _, v in extra], which), lb + 1e-9, ub - 1e-9)
    rmse_start, _ = rmse_of(p0)
    sol = least_squares(
        residuals, p0, bounds=(lb, ub), method="trf", x_scale=1.0, diff_step=1e-4,
        max_nfev=max_simulations, xtol=1e-8, ftol=1e-10,
    )
    n_res = sol.fun.size
    s2 = 2.0 * float(sol.cost) / max(n_res - sol.x.size, 1)
    try:
        cov = s2 * np.linalg.inv(sol.jac.T @ sol.jac)
        se_log = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        se_log = np.full(sol.x.size, math.inf)
    k, c = math.exp(sol.x[0]), math.exp(sol.x[1])
    rmse, sim = rmse_of(sol.x)
    return PlanarContactFit(
        k_n_per_m=k,
        c_ns_per_m=c,
        k_se_n_per_m=float(k * se_log[0]),
        c_se_ns_per_m=float(c * se_log[1]),
        start_k_n_per_m=float(k0),
        start_c_ns_per_m=float(c0),
        rmse=rmse,
        rmse_start=rmse_start,
        success=bool(sol.success),
        message=str(sol.message),
        n_simulations=n_sims[0],
        simulation=sim,
        rear_stiffness_ratio=vehicle_of(sol.x).rear_stiffness_ratio,
        yaw_inertia_kgm2=vehicle_of(sol.x).yaw_inertia_kgm2,
        yaw_damping_per_s=vehicle_of(sol.x).yaw_damping_per_s,
        friction_mu=(float(np.exp(sol.x[2 + names.index("mu")])) if fit_friction
                     else friction_mu),
        vehicle=vehicle_of(sol.x),
    )
