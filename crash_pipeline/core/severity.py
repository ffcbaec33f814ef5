"""Occupant impact severity of a vehicle impact test: EN 1317-1 ASI, THIV and PHD.

Definitions (docs/severity.md has the derivations, sources and assumptions):

* ASI, acceleration severity index (EN 1317-1:2010, impact severity indices and Annex A;
  EN 1317-1:1998 for the older form)::

      ASI(t) = sqrt((āx/12g)² + (āy/9g)² + (āz/10g)²)

  with ā the vehicle accelerations at the centre of gravity, filtered by a 4-pole phaseless
  Butterworth low-pass at 13 Hz (2010) or averaged over a moving 50 ms window (1998).
* THIV, theoretical head impact velocity (EN 1317-1): the head is a free body that keeps the
  vehicle's velocity at contact; the vehicle moves under its measured planar accelerations and
  yaw rate; THIV is the head's speed relative to the vehicle when it first reaches the flail
  space boundary (0.6 m forward or back, 0.3 m to either side of its starting point).
* PHD, post-impact head deceleration (EN 1317-1:1998): the largest 10 ms moving mean of the
  horizontal resultant vehicle acceleration after the head impact.
* Impact severity level (EN 1317-2:2010, Table 4): A, B, C for ASI <= 1.0, 1.4, 1.9, each with
  THIV <= 33 km/h.

The EN 12767:2007 classification (energy absorption category, occupant safety level) is in
``crash_pipeline.core.en12767``; it takes the ASI and THIV computed here.

Public API: ``asi``, ``thiv``, ``phd``, ``severity_level``, ``severity_report`` and the result
types ``ASIResult``, ``THIVResult``, ``PHDResult``. Inputs are SI (s, m/s², rad/s, m, m/s); the
outputs say their unit in their names (``_g``, ``_kmh``, ``_s``, ``_m``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from crash_pipeline.core.butterworth import butter2, filtfilt
from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.models._inputs import as_time
from crash_pipeline.core.units import KMH_PER_MPS, STANDARD_GRAVITY_MPS2
from crash_pipeline.errors import CrashInputError

__all__ = [
    "ASI_FILTER_HZ",
    "ASI_LIMITS_G",
    "ASI_PAD_S",
    "ASI_WINDOW_1998_S",
    "FLAIL_X_M",
    "FLAIL_Y_M",
    "LEVEL_ASI_LIMITS",
    "PHD_WINDOW_S",
    "THIV_LIMIT_KMH",
    "ASIResult",
    "PHDResult",
    "THIVResult",
    "asi",
    "phd",
    "severity_level",
    "severity_report",
    "thiv",
]

#: limit accelerations âx, ây, âz of the ASI, in g (EN 1317-1)
ASI_LIMITS_G = (12.0, 9.0, 10.0)
#: cut-off of the 2010 ASI filter, Hz: design frequency of the 2-pole section run both ways
ASI_FILTER_HZ = 13.0
#: zero padding added at both ends of the record before the 2010 filter, s
ASI_PAD_S = 0.5
#: moving-mean window of the 1998 ASI, s
ASI_WINDOW_1998_S = 0.050
#: moving-mean window of the PHD, s
PHD_WINDOW_S = 0.010
#: flail space: forward/backward and sideways distance from the head to the interior, m
FLAIL_X_M = 0.6
FLAIL_Y_M = 0.3
#: THIV limit of every impact severity level, km/h (EN 1317-2:2010, Table 4)
THIV_LIMIT_KMH = 33.0
#: ASI limit of each impact severity level (EN 1317-2:2010, Table 4), in order
LEVEL_ASI_LIMITS = (("A", 1.0), ("B", 1.4), ("C", 1.9))

_G = STANDARD_GRAVITY_MPS2
# t_s steps may differ from 1/fs by rounding and jitter of the stamps only: the moving windows
# count samples, so a 0.1 % step error is a 0.1 % window error.
_UNIFORM_RTOL = 1e-3


@dataclass(frozen=True)
class ASIResult:
    """ASI(t) and its maximum.

    ``asi`` has one value per input sample; for the 1998 form it is NaN where the 50 ms window
    centred on that sample runs past either end of the record. ``t_max_s`` is the time of the
    maximum in the input time base (1998: the centre of the window; the standard writes the
    mean over [t, t + δ], which has the same maximum δ/2 earlier).
    """

    t_s: np.ndarray
    asi: np.ndarray
    max: float
    t_max_s: float
    form: str


@dataclass(frozen=True)
class THIVResult:
    """Outcome of the flail-space model.

    ``thiv_kmh``, ``t_head_impact_s`` and ``wall`` are None when the head does not reach the
    flail-space boundary within the record; ``reason`` then says so. ``head_path_m`` is the
    head's displacement from its starting point in vehicle coordinates (x forward, y left),
    one row per sample of ``t_path_s`` from the start of free flight up to the impact (the
    impact point itself is the last row) or the end of the record. ``v_rel_mps`` is the
    relative velocity (x, y) in vehicle coordinates at the impact.
    """

    thiv_kmh: float | None
    t_head_impact_s: float | None
    wall: str | None
    t_path_s: np.ndarray
    head_path_m: np.ndarray
    v_rel_mps: tuple[float, float] | None
    reason: str | None


@dataclass(frozen=True)
class PHDResult:
    """Post-impact head deceleration: the maximum and the start of its 10 ms window."""

    phd_g: float | None
    t_max_s: float | None
    reason: str | None


# ----------------------------------------------------------------------------- input checks

def _channel(x: ArrayLike | None, n: int, name: str, where: str) -> np.ndarray:
    if x is None:
        return np.zeros(n)
    a = np.asarray(x, dtype=float)
    if a.shape != (n,):
        raise CrashInputError(where, f"{name} must be 1-D with as many samples as t_s ({n}), "
                                     f"got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise CrashInputError(where, f"{name} contains non-finite values")
    return a


def _uniform(t: np.ndarray, sample_rate_hz: float, where: str) -> float:
    """The sample rate, checked against the time base (moving windows count samples)."""
    fs = float(sample_rate_hz)
    if not np.isfinite(fs) or fs <= 0.0:
        raise CrashInputError(where, f"sample_rate_hz must be finite and > 0, got "
                                     f"{sample_rate_hz!r}")
    dt = np.diff(t)
    if np.max(np.abs(dt * fs - 1.0)) > _UNIFORM_RTOL:
        raise CrashInputError(where, f"t_s is not sampled uniformly at {fs:g} Hz")
    return fs


def _window_samples(window_s: float, fs: float, n: int, what: str, where: str) -> int:
    k = int(round(window_s * fs))
    if k < 1 or k >= n:
        raise CrashInputError(where, f"the {what} window of {window_s * 1e3:g} ms needs more "
                                     f"than {k} of the {n} samples at {fs:g} Hz")
    return k


def _moving_mean(x: np.ndarray, k: int, dt: float) -> np.ndarray:
    """(1/δ)·∫_t^{t+δ} x dt with δ = k·dt, by the trapezoid rule; NaN where t+δ > t_end."""
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (x[1:] + x[:-1]) * dt)))
    out = np.full(x.size, np.nan)
    out[: x.size - k] = (integral[k:] - integral[:-k]) / (k * dt)
    return out


def _centred(forward: np.ndarray, shift: int) -> np.ndarray:
    """The forward-window means moved to the window centres (NaN where none is defined)."""
    out = np.full(forward.size, np.nan)
    out[shift:] = forward[: forward.size - shift]
    return out


# ---------------------------------------------------------------------------------- the ASI

def _filter_2010(x: np.ndarray, fs: float, cutoff_hz: float) -> np.ndarray:
    # "4-pole phaseless Butterworth" in the sense of ISO 6487 Annex A / SAE J211: a 2-pole
    # Butterworth run forward and then backward (squared magnitude, zero phase). Zero padding:
    # the vehicle is taken to move freely (no acceleration) before and after the record.
    if not 0.0 < cutoff_hz < fs / 2.0:
        raise CrashInputError("asi", f"the {cutoff_hz:g} Hz filter needs a sample rate above "
                                     f"{2 * cutoff_hz:g} Hz, got {fs:g}")
    pad = int(round(ASI_PAD_S * fs))
    padded = np.concatenate((np.zeros(pad), x, np.zeros(pad)))
    return filtfilt(*butter2(cutoff_hz, fs, "low"), padded, padlen=0)[pad: pad + x.size]


def asi(t_s: ArrayLike, ax: ArrayLike, ay: ArrayLike, az: ArrayLike | None = None, *,
        sample_rate_hz: float, form: str = "2010", filter_hz: float = ASI_FILTER_HZ
        ) -> ASIResult:
    """Acceleration severity index ASI(t), its maximum and the time of the maximum.

    EN 1317-1:2010 (impact severity indices; Annex A, calculation of the ASI) and
    EN 1317-1:1998: ASI(t) = sqrt((āx/âx)² + (āy/ây)² + (āz/âz)²) with the limit accelerations
    âx = 12 g, ây = 9 g, âz = 10 g (g = 9.80665 m/s²) and

    * ``form="2010"``: ā = each channel filtered by a 4-pole phaseless Butterworth low-pass
      with 13 Hz cut-off, realised as ``scipy.signal.butter(2, 13, fs=...)`` applied forward
      and backward (``sosfiltfilt``), i.e. the ISO 6487 Annex A construction: gain -6 dB at
      13 Hz, -3 dB at 10.4 Hz, 80 dB/decade, no phase shift. The record is padded with 0.5 s
      of zeros at both ends before filtering.
      ``filter_hz`` moves the design frequency of the 2-pole section (default 13 Hz; the
      reading of "cut-off" as the -3 dB point of the pair instead would be 13/0.802 = 16.2 Hz,
      see docs/severity.md).
    * ``form="1998"``: ā(t) = (1/δ)·∫_t^{t+δ} a dt, the 50 ms moving mean (δ = 0.05 s).

    ``ax``, ``ay``, ``az``: vehicle accelerations at the centre of gravity in m/s², vehicle
    axes, expected CFC 180 filtered (EN 1317-1 instrumentation). ``az=None`` counts the vertical
    term as 0: the result is then the planar ASI, a lower bound of the full one.
    ``t_s`` must be uniformly sampled at ``sample_rate_hz``.
    """
    where = "asi"
    t = as_time(t_s, where)
    n = t.size
    fs = _uniform(t, sample_rate_hz, where)
    chans = [_channel(ax, n, "ax", where), _channel(ay, n, "ay", where),
             _channel(az, n, "az", where)]
    if form == "2010":
        smoothed = [_filter_2010(c, fs, filter_hz) for c in chans]
    elif form == "1998":
        k = _window_samples(ASI_WINDOW_1998_S, fs, n, "1998 ASI", where)
        # centred windows, so that the time of the maximum lines up with the zero-phase 2010 form
        smoothed = [_centred(_moving_mean(c, k, 1.0 / fs), k // 2) for c in chans]
    else:
        raise CrashInputError(where, f"form must be '2010' or '1998', got {form!r}")
    ratio_sq = sum((s / (lim * _G)) ** 2 for s, lim in zip(smoothed, ASI_LIMITS_G, strict=True))
    series = np.sqrt(ratio_sq)
    i = int(np.nanargmax(series))
    return ASIResult(t_s=t, asi=series, max=float(series[i]), t_max_s=float(t[i]), form=form)


# --------------------------------------------------------------------------------- the THIV

def _first_crossing(qx: np.ndarray, qy: np.ndarray, fx: float, fy: float
                    ) -> tuple[int, float, str] | None:
    """First sample interval (i-1, i] in which |qx| reaches fx or |qy| reaches fy.

    Returns (i, fraction of the interval at the crossing, wall) or None.
    """
    hit = (np.abs(qx) >= fx) | (np.abs(qy) >= fy)
    if not np.any(hit):
        return None
    i = int(np.argmax(hit))
    if i == 0:
        return 0, 0.0, _wall(qx[0], qy[0], fx, fy)
    best: tuple[float, str] | None = None
    for q, f, walls in ((qx, fx, ("front", "rear")), (qy, fy, ("left", "right"))):
        for sign, wall in zip((1.0, -1.0), walls, strict=True):
            a, b = sign * q[i - 1], sign * q[i]
            if b >= f > a:
                frac = (f - a) / (b - a)
                if best is None or frac < best[0]:
                    best = (frac, wall)
    assert best is not None  # some coordinate crossed its wall in this interval
    return i, best[0], best[1]


def _wall(qx: float, qy: float, fx: float, fy: float) -> str:
    if abs(qx) / fx >= abs(qy) / fy:
        return "front" if qx > 0 else "rear"
    return "left" if qy > 0 else "right"


def thiv(t_s: ArrayLike, ax_cg: ArrayLike, ay_cg: ArrayLike, yaw_rate_radps: ArrayLike | None,
         *, v0_mps: float, head_offset_m: tuple[float, float] = (0.0, 0.0),
         flail_x_m: float = FLAIL_X_M, flail_y_m: float = FLAIL_Y_M, t0_s: float = 0.0
         ) -> THIVResult:
    """Theoretical head impact velocity by the flail-space model of EN 1317-1.

    EN 1317-1 (THIV: the occupant's head as a freely moving object). From ``t0_s`` (contact;
    the first sample at or after it) on:

    * vehicle: yaw ψ = ∫ r dt (ψ = 0 at t0, so the ground X axis is the vehicle's heading at
      contact); ground-frame acceleration R(ψ)·(ax, ay); velocity (v0, 0) + ∫ that; position
      ∫ velocity (trapezoid rule throughout). The vehicle is taken to move along its own x
      axis at contact (no sideslip).
    * head: starts at ``head_offset_m`` from the centre of gravity (vehicle axes) with the
      vehicle's velocity at contact (v0, 0), then moves in a straight line (no forces).
    * relative displacement in vehicle coordinates: q = R(ψ)ᵀ·(r_head - r_cg) - head_offset;
      impact at the first instant T when |q_x| = ``flail_x_m`` (front/rear) or |q_y| =
      ``flail_y_m`` (left/right), located by linear interpolation between samples.
    * THIV = |dq/dt| at T in km/h: the time derivative of the vehicle-frame displacement,
      i.e. the head's velocity relative to the interior point it meets (the yaw term ω × q
      included).

    ``ax_cg``, ``ay_cg``: m/s², vehicle axes (x forward, y left), at the centre of gravity.
    ``yaw_rate_radps``: rad/s about z up; None counts it as 0. Returns a ``THIVResult``; when
    the head stays inside the flail space for the whole record, THIV is None with the reason.
    """
    where = "thiv"
    t = as_time(t_s, where)
    n = t.size
    ax_b = _channel(ax_cg, n, "ax_cg", where)
    ay_b = _channel(ay_cg, n, "ay_cg", where)
    r = _channel(yaw_rate_radps, n, "yaw_rate_radps", where)
    v0 = float(v0_mps)
    fx, fy = float(flail_x_m), float(flail_y_m)
    x0, y0 = (float(c) for c in head_offset_m)
    if not all(np.isfinite(v) for v in (v0, fx, fy, x0, y0)) or fx <= 0.0 or fy <= 0.0:
        raise CrashInputError(where, "v0_mps and head_offset_m must be finite, flail_x_m and "
                                     "flail_y_m finite and > 0")
    i0 = int(np.searchsorted(t, float(t0_s), side="left"))
    if i0 > n - 2:
        raise CrashInputError(where, f"t0_s = {t0_s!r} leaves fewer than 2 samples")
    t, ax_b, ay_b, r = t[i0:], ax_b[i0:], ay_b[i0:], r[i0:]
    tau = t - t[0]
    from scipy.integrate import cumulative_trapezoid

    psi = cumulative_trapezoid(r, t, initial=0.0)
    c, s = np.cos(psi), np.sin(psi)
    vx = v0 + cumulative_trapezoid(ax_b * c - ay_b * s, t, initial=0.0)
    vy = cumulative_trapezoid(ax_b * s + ay_b * c, t, initial=0.0)
    px_cg = cumulative_trapezoid(vx, t, initial=0.0)
    py_cg = cumulative_trapezoid(vy, t, initial=0.0)

    # head minus centre of gravity, ground frame
    dx = x0 + v0 * tau - px_cg
    dy = y0 - py_cg
    dvx, dvy = v0 - vx, -vy
    # vehicle frame: position, and its time derivative (R(ψ)ᵀ·d)' = R(ψ)ᵀ·d' + ω·(py, -px)
    px = dx * c + dy * s
    py = -dx * s + dy * c
    ux = dvx * c + dvy * s + r * py
    uy = -dvx * s + dvy * c - r * px
    qx, qy = px - x0, py - y0

    found = _first_crossing(qx, qy, fx, fy)
    if found is None:
        reach = max(np.max(np.abs(qx)) / fx, np.max(np.abs(qy)) / fy)
        return THIVResult(
            thiv_kmh=None, t_head_impact_s=None, wall=None, t_path_s=t,
            head_path_m=np.column_stack((qx, qy)), v_rel_mps=None,
            reason=(f"the head did not reach the flail-space boundary within the record "
                    f"(to t = {t[-1]:.4f} s it reached {100 * reach:.0f} % of the way)"))
    i, frac, wall = found

    def at(a: np.ndarray) -> float:
        return float(a[i]) if i == 0 else float(a[i - 1] + frac * (a[i] - a[i - 1]))

    t_hit = at(t)
    vrel = (at(ux), at(uy))
    path = np.column_stack((qx[:i], qy[:i]))
    path = np.vstack((path, [[at(qx), at(qy)]]))
    t_path = np.append(t[:i], t_hit)
    return THIVResult(thiv_kmh=float(np.hypot(*vrel)) * KMH_PER_MPS, t_head_impact_s=t_hit,
                      wall=wall, t_path_s=t_path, head_path_m=path, v_rel_mps=vrel,
                      reason=None)


# ---------------------------------------------------------------------------------- the PHD

def phd(t_s: ArrayLike, ax_cg: ArrayLike, ay_cg: ArrayLike, t_head_impact_s: float | None, *,
        sample_rate_hz: float | None = None) -> PHDResult:
    """Post-impact head deceleration, g: max of the 10 ms moving mean after the head impact.

    EN 1317-1:1998 (PHD): after the theoretical head impact the head is taken to move with the
    vehicle, so its deceleration is the vehicle's. PHD = max over t >= T of
    (1/δ)·∫_t^{t+δ} sqrt(ax² + ay²) dt with δ = 10 ms (the moving mean of the horizontal
    resultant, in g). ``t_head_impact_s`` None (no head impact) gives None with the reason.
    The sample rate is taken from ``t_s`` unless given.
    """
    where = "phd"
    t = as_time(t_s, where)
    n = t.size
    ax_b = _channel(ax_cg, n, "ax_cg", where)
    ay_b = _channel(ay_cg, n, "ay_cg", where)
    if t_head_impact_s is None:
        return PHDResult(None, None, "no theoretical head impact, so no post-impact phase")
    fs = _uniform(t, (n - 1) / (t[-1] - t[0]) if sample_rate_hz is None else sample_rate_hz,
                  where)
    k = _window_samples(PHD_WINDOW_S, fs, n, "PHD", where)
    mean = _moving_mean(np.hypot(ax_b, ay_b), k, 1.0 / fs)
    sel = (t >= float(t_head_impact_s)) & np.isfinite(mean)
    if not np.any(sel):
        return PHDResult(None, None, f"no full {PHD_WINDOW_S * 1e3:g} ms window after the head "
                                     f"impact at t = {t_head_impact_s:.4f} s")
    idx = np.flatnonzero(sel)
    j = idx[int(np.argmax(mean[idx]))]
    return PHDResult(float(mean[j]) / _G, float(t[j]), None)


# ---------------------------------------------------------------------- levels and report

def severity_level(asi_value: float, thiv_kmh: float | None) -> str:
    """EN 1317-2:2010 Table 4 impact severity level: "A", "B", "C" or "none: <reason>".

    A: ASI <= 1.0, B: ASI <= 1.4, C: ASI <= 1.9, each with THIV <= 33 km/h. A THIV of None
    (no head impact within the record) gives no level: the record does not show the head
    impact the level needs. PHD is no criterion of the 2010 levels.
    """
    a = float(asi_value)
    if not np.isfinite(a) or a < 0.0:
        return f"none: ASI {asi_value!r} is not a finite value >= 0"
    if thiv_kmh is None:
        return "none: THIV undetermined (no head impact within the record)"
    if thiv_kmh > THIV_LIMIT_KMH:
        return f"none: THIV {thiv_kmh:.1f} km/h > {THIV_LIMIT_KMH:g} km/h"
    for level, limit in LEVEL_ASI_LIMITS:
        if a <= limit:
            return level
    return f"none: ASI {a:.2f} > {LEVEL_ASI_LIMITS[-1][1]:g}"


def _num(x: float | None, digits: int = 4) -> float | None:
    return None if x is None else round(float(x), digits)


def severity_report(t_s: ArrayLike, ax_cg: ArrayLike, ay_cg: ArrayLike,
                    az_cg: ArrayLike | None, yaw_rate_radps: ArrayLike | None, *,
                    sample_rate_hz: float, v0_mps: float, contact_time_s: float,
                    cfc: int | None = 180, head_offset_m: tuple[float, float] = (0.0, 0.0)
                    ) -> dict[str, Any]:
    """The report.json ``severity`` section of one test; times are from contact.

    The accelerations (m/s², vehicle axes, at the centre of gravity) and the yaw rate are
    CFC ``cfc`` filtered first (ISO 6487; EN 1317-1 asks for CFC 180 data; None: as given).
    Then ``asi`` in both forms, ``thiv`` from contact with the head at ``head_offset_m``,
    ``phd`` after the head impact, and ``severity_level`` from the 2010 ASI and the THIV.
    ``az_cg`` None: the ASI's vertical term is 0; ``yaw_rate_radps`` None: no yaw.
    """
    t = as_time(t_s, "severity_report") - float(contact_time_s)
    n = t.size
    chans = {"ax": _channel(ax_cg, n, "ax_cg", "severity_report"),
             "ay": _channel(ay_cg, n, "ay_cg", "severity_report")}
    if az_cg is not None:
        chans["az"] = _channel(az_cg, n, "az_cg", "severity_report")
    if yaw_rate_radps is not None:
        chans["r"] = _channel(yaw_rate_radps, n, "yaw_rate_radps", "severity_report")
    if cfc is not None:
        chans = {k: cfc_filter(v, sample_rate_hz, cfc) for k, v in chans.items()}
    ax, ay, az, r = chans["ax"], chans["ay"], chans.get("az"), chans.get("r")

    a10 = asi(t, ax, ay, az, sample_rate_hz=sample_rate_hz, form="2010")
    a98 = asi(t, ax, ay, az, sample_rate_hz=sample_rate_hz, form="1998")
    th = thiv(t, ax, ay, r, v0_mps=v0_mps, head_offset_m=head_offset_m, t0_s=0.0)
    ph = phd(t, ax, ay, th.t_head_impact_s, sample_rate_hz=sample_rate_hz)
    notes = []
    if az is None:
        notes.append("no vertical acceleration: the ASI's z term is 0 (planar ASI)")
    if r is None:
        notes.append("no yaw rate: the THIV assumes no yaw")
    if th.reason:
        notes.append(th.reason)
    if ph.reason:
        notes.append(f"PHD: {ph.reason}")
    return {
        "asi_2010": _num(a10.max),
        "t_asi_2010_s": _num(a10.t_max_s),
        "asi_1998": _num(a98.max),
        "t_asi_1998_s": _num(a98.t_max_s),
        "thiv_kmh": _num(th.thiv_kmh, 2),
        "t_head_impact_s": _num(th.t_head_impact_s),
        "head_impact_wall": th.wall,
        "phd_g": _num(ph.phd_g, 2),
        "t_phd_s": _num(ph.t_max_s),
        "level": severity_level(a10.max, th.thiv_kmh),
        "notes": notes,
        "settings": {
            "cfc": cfc, "flail_x_m": FLAIL_X_M, "flail_y_m": FLAIL_Y_M,
            "head_offset_m": [float(head_offset_m[0]), float(head_offset_m[1])],
            "v0_mps": float(v0_mps), "asi_filter_hz": ASI_FILTER_HZ,
            "asi_window_1998_s": ASI_WINDOW_1998_S, "phd_window_s": PHD_WINDOW_S,
        },
        "definitions": {
            "asi_2010": "EN 1317-1:2010: max of sqrt((ax/12g)^2+(ay/9g)^2+(az/10g)^2), each "
                        "channel 4-pole phaseless Butterworth 13 Hz (2-pole forward-backward)",
            "asi_1998": "EN 1317-1:1998: as asi_2010 with 50 ms moving means",
            "thiv_kmh": "EN 1317-1: free head from contact, speed relative to the vehicle at "
                        "0.6 m forward/back or 0.3 m sideways, vehicle planar motion with yaw",
            "phd_g": "EN 1317-1:1998: max 10 ms moving mean of the horizontal resultant "
                     "after the head impact",
            "level": "EN 1317-2:2010 Table 4: A/B/C for ASI <= 1.0/1.4/1.9 with THIV <= 33 km/h",
            "en12767": "EN 12767:2007 (not the 2019 edition's lettered classes; check the "
                       "tables against your copy): Table 2 HE/LE/NE from the exit speed, "
                       "Table 3 occupant safety level 3/2/1 from ASI and THIV, 35 km/h test: "
                       "ASI <= 1.0 and THIV <= 27 km/h",
        },
    }
