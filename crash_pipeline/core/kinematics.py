"""Crash kinematics: contact detection, velocity and dynamic crush, rebound, yaw angle.

All quantities are SI inside (s, m, m/s, m/s², rad). Axes follow REP-103 body axes at the
sensor (x forward, y left, z up): a frontal impact is a large *negative* x acceleration and the
vehicle velocity is forward-positive.

References
----------
- Seed report (000_82d60cf64dfa270a), ch. 4.2.3 and 4.3.1: velocity and dynamic crush by
  integrating the CFC 180 acceleration from contact; filtered maximum dynamic crush 50.17 cm at
  74.6 ms; "the rebound ... continues ... to a certain limit where the deceleration becomes zero".
- Seed report ch. 4.2.2: yaw angle by integrating the yaw rate.
- Seed report Appendix C (SAE J211-1 channel class selection) -> :data:`SAE_J211_CHANNEL_CLASS`.
- Kelvin model closed form: docs/method.md (the Kelvin model), as in
  M. Huang, *Vehicle Crash Mechanics* (CRC, 2002), ch. 3 (spring-damper model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2

__all__ = [
    "STANDARD_GRAVITY_MPS2",
    "SAE_J211_CHANNEL_CLASS",
    "Kinematics",
    "detect_contact",
    "integrate_from",
    "integrate_kinematics",
    "yaw_angle",
    "kinematics_summary",
]

#: SAE J211-1 channel class selection for vehicle structural acceleration (seed report
#: Appendix C, Table C.1). ``integration``: acceleration integrated for velocity or
#: displacement; ``total_vehicle_comparison``: comparing vehicles' pulses.
SAE_J211_CHANNEL_CLASS: MappingProxyType[str, int] = MappingProxyType(
    {
        "integration": 180,
        "total_vehicle_comparison": 60,
        "collision_simulation_input": 60,
        "component_analysis": 600,
        "barrier_face_force": 60,
        "belt_restraint_load": 60,
        # Short aliases, the keys of config/analysis.yaml ``channel_class``.
        "total_vehicle": 60,
        "component": 600,
    }
)

# Samples closer than this fraction of a sampling interval count as "at" an instant, so that a
# contact time given as k/fs lands exactly on sample k despite floating-point rounding.
_TIME_TOLERANCE_FRACTION = 1e-6


def _as_1d_finite(name: str, values: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: contains non-finite samples")
    return arr


def _check_time_axis(t_s: NDArray[np.float64], n: int) -> None:
    if t_s.shape != (n,):
        raise ValueError(f"t_s: shape {t_s.shape} does not match the samples ({n},)")
    if n < 2:
        raise ValueError("t_s: need at least 2 samples")
    if not np.all(np.diff(t_s) > 0):
        raise ValueError("t_s: time stamps must be strictly increasing")


def _first_index_at_or_after(t_s: NDArray[np.float64], t0_s: float) -> int:
    """Index of the first sample at or after ``t0_s`` (with a rounding tolerance)."""
    dt_s = float(np.median(np.diff(t_s)))
    return int(np.searchsorted(t_s, t0_s - _TIME_TOLERANCE_FRACTION * dt_s, side="left"))


def integrate_from(
    t_s: ArrayLike, y: ArrayLike, t0_s: float, y_at_t0: float | None = None
) -> NDArray[np.float64]:
    """Running integral ``I(t_i) = ∫_{t0}^{t_i} y dt`` of the piecewise-linear interpolant of ``y``.

    Trapezoidal rule (scipy ``cumulative_trapezoid``); ``t0_s`` may fall between samples: the
    partial interval is integrated exactly for the linear interpolant, with ``y(t0)`` either
    interpolated or given as ``y_at_t0`` (to honour a known value, e.g. the speed at contact).
    Samples before ``t0_s`` get the (negative-orientation) integral back to them, so ``I`` is
    zero at ``t0`` and continuous across it.

    Parameters
    ----------
    t_s : strictly increasing sample times, s.
    y : samples, same length.
    t0_s : lower limit, s, within ``[t_s[0], t_s[-1]]``.
    y_at_t0 : value of ``y`` at ``t0`` (default: linear interpolation).
    """
    t = np.asarray(t_s, dtype=np.float64)
    v = np.asarray(y, dtype=np.float64)
    _check_time_axis(t, v.size)
    dt_s = float(np.median(np.diff(t)))
    tol_s = _TIME_TOLERANCE_FRACTION * dt_s
    if not (t[0] - tol_s <= t0_s <= t[-1] + tol_s):
        raise ValueError(f"t0_s={t0_s!r} outside the record [{t[0]!r}, {t[-1]!r}]")
    i0 = _first_index_at_or_after(t, t0_s)
    if i0 < t.size and abs(t[i0] - t0_s) <= tol_s:
        # The lower limit sits on a sample: integrate from it exactly; an explicit y_at_t0
        # still wins (it may be the value just after a jump at contact).
        t0_s = float(t[i0])
    # scipy.integrate and scipy.ndimage are imported where used: the nodes that import this
    # module for its cheap helpers start ~0.5 s sooner
    from scipy.integrate import cumulative_trapezoid

    y0 = float(np.interp(t0_s, t, v)) if y_at_t0 is None else float(y_at_t0)
    cum = cumulative_trapezoid(v, t, initial=0.0)
    out = np.empty_like(v)
    if i0 >= t.size:  # t0 at the last sample (within tolerance)
        i0 = t.size - 1
    # Forward part: partial trapezoid [t0, t_i0], then the grid trapezoids from i0 on.
    first = (t[i0] - t0_s) * (y0 + v[i0]) / 2.0
    out[i0:] = first + (cum[i0:] - cum[i0])
    # Backward part (samples strictly before t0): integral from t0 down to them is negative.
    if i0 > 0:
        back = (t0_s - t[i0 - 1]) * (y0 + v[i0 - 1]) / 2.0
        out[:i0] = -(back + (cum[i0 - 1] - cum[:i0]))
    return out


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Longitudinal crash kinematics from a body-x acceleration (seed report ch. 4.3.1).

    Times ``t_*_s`` are seconds **from contact**; ``contact_time_s`` is on the input time axis.
    Arrays are read-only and aligned with the input samples.

    Attributes
    ----------
    t_s : input sample times, s.
    velocity_mps : forward velocity; ``impact_speed_mps`` at and before contact.
    crush_m : dynamic crush = forward displacement since contact; 0 before contact (the
        structure is not yet deformed; pre-contact accelerations are not integrated).
    max_crush_m, t_max_crush_s : crush peak between contact and the pulse end, sub-sample
        refined by a parabola through the three samples around the discrete maximum. If the
        maximum is the last sample (vehicle still moving forward at the end of the record) no
        refinement is done.
    t_zero_velocity_s : first zero crossing of the velocity after contact (linear
        interpolation); NaN if the velocity never reaches zero.
    t_pulse_end_s : end of the contact (rebound) phase, see :func:`integrate_kinematics`; NaN if
        the record ends during the pulse.
    rebound_speed_mps : separation speed ``max(0, -v(t_pulse_end))``, >= 0.
    peak_rebound_speed_mps : ``max(0, -min v)`` between zero velocity and the pulse end: the
        speed when the contact force passes zero, >= ``rebound_speed_mps`` (for a Kelvin model it
        exceeds ``e·v0`` because the model's damper pulls at the end of its half cycle).
    restitution : ``rebound_speed_mps / impact_speed_mps``.
    delta_v_mps : velocity change over the pulse ``v0 - v(t_pulse_end)`` (= v0 + rebound when the
        vehicle rebounds).
    """

    t_s: NDArray[np.float64]
    velocity_mps: NDArray[np.float64]
    crush_m: NDArray[np.float64]
    contact_time_s: float
    impact_speed_mps: float
    max_crush_m: float
    t_max_crush_s: float
    t_zero_velocity_s: float
    t_pulse_end_s: float
    rebound_speed_mps: float
    peak_rebound_speed_mps: float
    restitution: float
    delta_v_mps: float


def _parabolic_peak(t: NDArray[np.float64], y: NDArray[np.float64], i: int) -> tuple[float, float]:
    """Vertex of the parabola through samples i-1, i, i+1 (exact for non-uniform spacing)."""
    if i <= 0 or i >= y.size - 1:
        return float(t[i]), float(y[i])
    tc = t[i]
    x = t[i - 1 : i + 2] - tc  # centre on the peak sample for conditioning
    c2, c1, c0 = np.polyfit(x, y[i - 1 : i + 2], 2)
    if not c2 < 0.0:  # flat or not a maximum: keep the sample
        return float(tc), float(y[i])
    dx = -c1 / (2.0 * c2)
    # The vertex of a true local maximum lies within the neighbouring intervals.
    dx = float(np.clip(dx, x[0], x[2]))
    return float(tc + dx), float(c0 + c1 * dx + c2 * dx * dx)


def _first_run(mask: NDArray[np.bool_], hold: int) -> int:
    """First index i with ``mask[i:i+hold]`` all True, or -1 (runs cut by the record end fail)."""
    hold = max(1, int(hold))
    if mask.size < hold:
        return -1
    cs = np.concatenate(([0], np.cumsum(mask, dtype=np.int64)))
    full = np.flatnonzero(cs[hold:] - cs[:-hold] == hold)
    return int(full[0]) if full.size else -1


def integrate_kinematics(
    t_s: ArrayLike,
    accel_mps2: ArrayLike,
    impact_speed_mps: float,
    contact_time_s: float,
    *,
    pulse_end_threshold_g: float = 1.0,
    pulse_end_hold_s: float = 20e-3,
    pulse_end_smooth_s: float = 1e-3,
) -> Kinematics:
    """Velocity, dynamic crush, maximum crush and rebound by integration from contact.

    ``v(t) = v0 + ∫_{tc}^{t} a dt`` and ``crush(t) = ∫_{tc}^{t} v dt`` (trapezoidal rule, scipy
    ``cumulative_trapezoid``; seed report ch. 4.3.1, CFC 180 data per SAE J211 Appendix C). The
    acceleration at a contact instant between samples is linearly interpolated; a contact on a
    sample uses that sample (so a pulse that jumps at contact is integrated exactly).

    Rebound (separation) speed — definition
        After the velocity has crossed zero, the contact phase ends at ``t_pulse_end``: the first
        instant at which ``|a|`` (smoothed by a centred ``pulse_end_smooth_s`` moving average)
        falls below ``pulse_end_threshold_g`` and stays below it for ``pulse_end_hold_s``. This
        is the seed's "rebound ... to a certain limit where the deceleration becomes zero"
        (ch. 4.3.1). ``rebound = max(0, -v(t_pulse_end))``. The hold (default 20 ms) must be
        longer than the time ``a`` spends inside the band while it changes sign during the
        rebound (≈ 13 ms at 1 g for a 6 Hz Kelvin pulse), so that a sign change is not taken
        for the end of contact. Using ``v`` at the pulse end rather
        than ``min(v)`` over the rest of the record keeps a bias-driven velocity drift or the
        post-crash rolling of the noisy rest phase out of the result. For a Kelvin model whose
        force is cut at the end of its half cycle this gives ``e·v0`` with
        ``e = exp(-πζ/√(1-ζ²))``. If the record ends inside the pulse, the last sample is used
        and ``t_pulse_end_s`` is NaN. If ``v`` never reaches zero, the end is searched after
        the deceleration peak and the rebound is 0.

    Parameters
    ----------
    t_s : sample times, s, strictly increasing (the pipeline uses 0 at the first sample).
    accel_mps2 : body-x acceleration, m/s², filtered (CFC 180 for integration); negative
        while the vehicle decelerates.
    impact_speed_mps : forward speed at contact, m/s, > 0.
    contact_time_s : contact instant on the ``t_s`` axis, s.
    pulse_end_threshold_g, pulse_end_hold_s, pulse_end_smooth_s : pulse-end rule above.

    Returns
    -------
    Kinematics
    """
    a = _as_1d_finite("accel_mps2", accel_mps2)
    t = np.asarray(t_s, dtype=np.float64)
    _check_time_axis(t, a.size)
    if not np.all(np.isfinite(t)):
        raise ValueError("t_s: contains non-finite values")
    v0 = float(impact_speed_mps)
    if not (math.isfinite(v0) and v0 > 0.0):
        raise ValueError(f"impact_speed_mps must be finite and > 0, got {impact_speed_mps!r}")
    tc = float(contact_time_s)
    dt_s = float(np.median(np.diff(t)))
    if not (t[0] - _TIME_TOLERANCE_FRACTION * dt_s <= tc < t[-1]):
        raise ValueError(f"contact_time_s={tc!r} outside the record [{t[0]!r}, {t[-1]!r})")

    ic = _first_index_at_or_after(t, tc)
    on_sample = abs(t[ic] - tc) <= _TIME_TOLERANCE_FRACTION * dt_s
    a_c = float(a[ic]) if on_sample else float(np.interp(tc, t, a))
    vel = v0 + integrate_from(t, a, tc, y_at_t0=a_c)
    vel[:ic] = v0
    crush = integrate_from(t, vel, tc, y_at_t0=v0)
    crush[:ic] = 0.0

    # Time of zero velocity: first sample after contact with v <= 0, linearly interpolated.
    post = np.flatnonzero(vel[ic:] <= 0.0)
    if post.size:
        iz = ic + int(post[0])
        if iz == ic:
            t_zero = tc
        else:
            v_a, v_b = vel[iz - 1], vel[iz]
            t_zero = float(t[iz - 1] + (t[iz] - t[iz - 1]) * v_a / (v_a - v_b))
    else:
        iz = -1
        t_zero = math.nan

    # End of pulse (rebound phase), see the docstring.
    from scipy.ndimage import uniform_filter1d

    win = max(1, int(round(pulse_end_smooth_s / dt_s)))
    a_s = uniform_filter1d(a, size=win, mode="nearest") if win > 1 else a
    start = iz if iz >= 0 else ic + int(np.argmin(a_s[ic:]))
    hold = max(1, int(round(pulse_end_hold_s / dt_s)))
    quiet = np.abs(a_s[start:]) < pulse_end_threshold_g * STANDARD_GRAVITY_MPS2
    rel = _first_run(quiet, hold)
    # A quiet run cut short by the record end is not a pulse end.
    if rel >= 0:
        ie = start + rel
        t_end = float(t[ie] - tc)
        v_end = float(vel[ie])
    else:
        ie = a.size - 1
        t_end = math.nan
        v_end = float(vel[-1])
    # Maximum crush: on the grid within the contact phase (a drifting rest phase cannot win),
    # then parabolic refinement.
    im = ic + int(np.argmax(crush[ic : ie + 1]))
    t_max, c_max = _parabolic_peak(t, crush, im)
    if c_max < crush[im]:  # numerical safety: the parabola can only raise the peak
        t_max, c_max = float(t[im]), float(crush[im])

    rebound = max(0.0, -v_end) if iz >= 0 else 0.0
    if iz >= 0:
        peak_rebound = max(rebound, -float(np.min(vel[iz : ie + 1])))
    else:
        peak_rebound = 0.0

    def _ro(x: NDArray[np.float64]) -> NDArray[np.float64]:
        x = np.array(x, dtype=np.float64, copy=True)
        x.flags.writeable = False
        return x

    return Kinematics(
        t_s=_ro(t),
        velocity_mps=_ro(vel),
        crush_m=_ro(crush),
        contact_time_s=tc,
        impact_speed_mps=v0,
        max_crush_m=float(c_max),
        t_max_crush_s=float(t_max - tc),
        t_zero_velocity_s=float(t_zero - tc),
        t_pulse_end_s=t_end,
        rebound_speed_mps=float(rebound),
        peak_rebound_speed_mps=float(peak_rebound),
        restitution=float(rebound / v0),
        delta_v_mps=float(v0 - v_end) if iz < 0 else float(v0 + rebound),
    )


def detect_contact(
    accel_x_mps2: ArrayLike,
    sample_rate_hz: float,
    *,
    threshold_g: float = 1.0,
    hold_s: float = 1e-3,
    smooth_s: float = 0.5e-3,
    noise_k: float = 4.0,
    min_rest_s: float = 1e-3,
    flank_max_g: float = 3.0,
    flank_max_s: float = 5e-3,
    flank_search_s: float = 3e-3,
    max_iterations: int = 8,
) -> float:
    """Contact instant, in seconds after the first sample, detected from a body-x acceleration.

    Method (threshold trigger + walk-back + flank extrapolation):

    1. Deceleration ``d = -a`` is lightly smoothed by a centred (zero-phase) moving average of
       ``smooth_s`` so that single noise spikes cannot trigger.
    2. Trigger: the first sample from which ``d`` exceeds ``rest + threshold_g·g`` for at least
       ``hold_s`` (a crash pulse is sustained, noise and ringing are not).
    3. Rest level and noise: median and MAD-based σ (robust to the start of the pulse leaking
       in) of ``d`` over the pre-trigger rest, i.e. from the first sample up to the current
       onset estimate.
    4. Walk back from the trigger to the last sample inside the noise band ``rest + k·σ``.
       Then fit a hinge ``rest + s·max(0, t - t0)`` by least squares to the *unsmoothed*
       samples from ``flank_search_s`` before that sample to the end of the rising flank (end
       of the hold, extended until ``rest + flank_max_g`` but at most ``flank_max_s`` after the
       trigger), scanning ``t0`` on a 1/20-sample grid. The hinge uses both the rest samples and
       the whole flank, so it has neither the lag of a band crossing (the pulse needs time to
       climb out of the band) nor the bias of a smoothed kink.
    5. Steps 3-4 are repeated with the rest window ending at the new onset until it moves by
       less than a sample. If the rest window becomes shorter than ``min_rest_s`` (the record
       starts at, or just before, contact) the flank is extrapolated to a zero rest level
       instead and the result clipped at 0.0; a signal already above the trigger at the first
       sample gives 0.0. When the record starts at contact the iteration shrinks the rest
       window (the "rest" is then the flank itself) until this fallback applies.

    The result is accurate for pulses that leave the rest level with a finite slope (real and
    half-sine pulses; typically within a fraction of a millisecond at 10 kHz). A pulse whose
    onset is tangent to the rest level (haversine) has no well-defined start under noise.

    Parameters
    ----------
    accel_x_mps2 : raw or lightly filtered body-x acceleration, m/s² (frontal: negative).
    sample_rate_hz : sampling rate, Hz.
    threshold_g, hold_s, smooth_s, noise_k, min_rest_s, flank_max_g, flank_max_s,
    flank_search_s, max_iterations : method settings (above).

    Raises
    ------
    ValueError
        Non-finite samples, or no sustained deceleration above the trigger level.
    """
    a = _as_1d_finite("accel_x_mps2", accel_x_mps2)
    fs = float(sample_rate_hz)
    if not (math.isfinite(fs) and fs > 0.0):
        raise ValueError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz!r}")
    n = a.size
    if n < 3:
        raise ValueError("accel_x_mps2: need at least 3 samples")
    from scipy.ndimage import uniform_filter1d

    win = max(1, int(round(smooth_s * fs)))
    d = -(uniform_filter1d(a, size=win, mode="nearest") if win > 1 else a)
    hold = max(1, int(round(hold_s * fs)))
    min_rest = max(5, int(round(min_rest_s * fs)))
    trigger = threshold_g * STANDARD_GRAVITY_MPS2

    d_raw = -a
    flank_max = flank_max_g * STANDARD_GRAVITY_MPS2
    search = max(1, int(round(flank_search_s * fs)))
    flank_cap = max(hold, int(round(flank_max_s * fs)))

    def onset_from(rest: float, band: float, i_trig: int) -> float:
        # Walk back from the trigger to the last sample inside the noise band.
        below = np.flatnonzero(d[:i_trig] <= band)
        i_band = int(below[-1]) if below.size else 0
        # Flank end: the end of the hold, extended until the pulse reaches flank_max_g (a
        # longer straight flank pins the onset better), capped at flank_max_s.
        i_hi = min(n, i_trig + hold)
        higher = np.flatnonzero(d[i_hi : min(n, i_trig + flank_cap)] >= rest + flank_max)
        i_hi = i_hi + int(higher[0]) if higher.size else min(n, i_trig + flank_cap)
        # Hinge fit on the unsmoothed samples (white noise, no smoothing lag):
        # d_j = rest + s·max(0, j - j0), least squares over s for each candidate j0 on a
        # 1/20-sample grid from a little before the band exit up to the trigger.
        j_lo = max(0, i_band - search)
        j = np.arange(j_lo, i_hi, dtype=np.float64)
        y = d_raw[j_lo:i_hi] - rest
        cand = np.arange(float(j_lo), float(i_trig) + 1e-9, 0.05)
        x = np.maximum(0.0, j[None, :] - cand[:, None])
        sxx = np.einsum("ij,ij->i", x, x)
        sxy = x @ y
        ok = sxx > 0.0
        sse = np.where(ok, -(sxy * sxy) / np.where(ok, sxx, 1.0), np.inf)
        sse[~(sxy > 0.0)] = np.inf  # the flank must rise
        if not np.any(np.isfinite(sse)):
            return float(i_band)
        return float(cand[int(np.argmin(sse))])

    # First pass: rest level assumed 0 (a zeroed accelerometer); refined below.
    i_trig = _first_run(d > trigger, hold)
    if i_trig < 0:
        raise ValueError(
            f"accel_x_mps2: no deceleration above {threshold_g} g sustained for {hold_s * 1e3} ms"
        )
    if i_trig == 0:
        return 0.0
    rest_end = i_trig
    onset = math.nan
    for _ in range(max_iterations):
        if rest_end < min_rest:
            # Too little pre-contact rest to estimate its level: the record starts at (or
            # within min_rest_s of) contact. Extrapolate the flank to zero instead.
            i_trig = _first_run(d > trigger, hold)
            return onset_from(0.0, 0.0, i_trig) / fs if i_trig > 0 else 0.0
        seg = d[:rest_end]
        med = float(np.median(seg))
        sigma = 1.482602218505602 * float(np.median(np.abs(seg - med)))  # MAD -> σ (Gaussian)
        i_trig = _first_run(d > med + trigger, hold)
        if i_trig < 0:
            raise ValueError("accel_x_mps2: no sustained deceleration above the rest level")
        if i_trig == 0:
            return 0.0
        new_onset = onset_from(med, med + noise_k * sigma, i_trig)
        converged = abs(new_onset - onset) < 1.0
        onset = new_onset
        # The rest window ends where the centred smoothing window starts to see the pulse.
        rest_end = int(math.floor(onset)) - win // 2
        if converged:
            break
    return onset / fs


def yaw_angle(
    t_s: ArrayLike, yaw_rate_radps: ArrayLike, contact_time_s: float
) -> NDArray[np.float64]:
    """Yaw angle ψ(t) = ∫_{tc}^{t} r dt, rad, zero at contact (seed report ch. 4.2.2).

    Trapezoidal integration of the gyro's yaw rate (body z, REP-103: positive turns left).
    Samples before contact get the angle relative to the heading at contact.
    """
    r = _as_1d_finite("yaw_rate_radps", yaw_rate_radps)
    return integrate_from(np.asarray(t_s, dtype=np.float64), r, float(contact_time_s))


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def kinematics_summary(k: Kinematics, impact_speed_mps: float,
                       contact_time_s: float) -> dict[str, Any]:
    """The scalar kinematics of report.json (shared by ``analyze`` and the kinematics node)."""
    return {
        "impact_speed_mps": float(impact_speed_mps),
        "max_crush_m": float(k.max_crush_m),
        "t_max_crush_s": float(k.t_max_crush_s),
        "rebound_speed_mps": float(k.rebound_speed_mps),
        "contact_time_s": float(contact_time_s),
        "t_zero_velocity_s": _finite_or_none(k.t_zero_velocity_s),
        "vehicle_stops": bool(math.isfinite(k.t_zero_velocity_s)),
        "t_pulse_end_s": _finite_or_none(k.t_pulse_end_s),
        "peak_rebound_speed_mps": float(k.peak_rebound_speed_mps),
        "restitution": float(k.restitution),
        "delta_v_mps": float(k.delta_v_mps),
    }
