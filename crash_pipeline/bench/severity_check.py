"""A second, independent implementation of the EN 1317-1 occupant severity indices.

It is written from the definitions in docs/severity.md and shares no code with
``crash_pipeline.core.severity``. The numerics differ on purpose, so that an error in either
shows up as a disagreement:

* ASI 2010: ``butter(2, 13 Hz, output="ba")`` and ``filtfilt`` on a record padded with 0.5 s of
  zeros (the core uses second-order sections and ``sosfiltfilt``).
* ASI 1998 and PHD: the moving means by ``np.convolve`` with trapezoid weights (the core takes
  differences of a running integral).
* THIV: the head's motion integrated in the vehicle frame by ``solve_ivp`` (the core integrates
  the vehicle in the ground frame by the trapezoid rule and rotates). The impact instant is an
  event of the solver, located on its dense output (the core interpolates between samples).

Inputs: SI units, vehicle axes (REP-103: x forward, y left, z up), centre-of-gravity
accelerations in m/s² and the yaw rate in rad/s, sampled uniformly at ``sample_rate_hz``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.integrate import solve_ivp
from scipy.signal import butter, filtfilt

from .sensors import G

__all__ = ["ThivCheck", "asi_1998", "asi_2010", "phd_g", "severity_check", "thiv"]

_LIMITS_G = np.array([12.0, 9.0, 10.0])  # âx, ây, âz of the ASI (EN 1317-1)
_CUTOFF_HZ = 13.0
_PAD_S = 0.5
_ASI_WINDOW_S = 0.050
_PHD_WINDOW_S = 0.010
_FLAIL_X_M = 0.6
_FLAIL_Y_M = 0.3
_KMH_PER_MPS = 3.6


def _stack(ax: ArrayLike, ay: ArrayLike, az: ArrayLike | None) -> np.ndarray:
    x = np.asarray(ax, dtype=float)
    y = np.asarray(ay, dtype=float)
    z = np.zeros_like(x) if az is None else np.asarray(az, dtype=float)
    if not x.shape == y.shape == z.shape or x.ndim != 1:
        raise ValueError("ax, ay and az must be 1-D arrays of one length")
    return np.vstack((x, y, z))


def _asi_of(smoothed: np.ndarray) -> np.ndarray:
    return np.sqrt(np.sum((smoothed / (_LIMITS_G[:, None] * G)) ** 2, axis=0))


def asi_2010(ax: ArrayLike, ay: ArrayLike, az: ArrayLike | None = None, *,
             sample_rate_hz: float) -> float:
    """max ASI(t), each channel through a 2-pole 13 Hz Butterworth run forward and backward."""
    acc = _stack(ax, ay, az)
    b, a = butter(2, _CUTOFF_HZ, btype="lowpass", fs=sample_rate_hz, output="ba")
    pad = np.zeros((3, int(round(_PAD_S * sample_rate_hz))))
    padded = np.hstack((pad, acc, pad))
    smooth = filtfilt(b, a, padded, axis=1, padtype=None)[:, pad.shape[1]: pad.shape[1]
                                                           + acc.shape[1]]
    return float(np.max(_asi_of(smooth)))


def _window_mean(x: np.ndarray, window_s: float, sample_rate_hz: float) -> np.ndarray:
    """(1/δ)∫_t^{t+δ} x dt for every window inside the record (trapezoid weights)."""
    k = int(round(window_s * sample_rate_hz))
    if not 1 <= k < x.size:
        raise ValueError(f"a {window_s * 1e3:g} ms window needs more than {x.size} samples")
    w = np.ones(k + 1)
    w[0] = w[-1] = 0.5
    # np.convolve flips the kernel; w is symmetric. Entry i is the window [t_i, t_i + δ].
    return np.convolve(x, w / k, mode="valid")


def asi_1998(ax: ArrayLike, ay: ArrayLike, az: ArrayLike | None = None, *,
             sample_rate_hz: float) -> float:
    """max ASI(t) with 50 ms moving means of the channels."""
    acc = _stack(ax, ay, az)
    means = np.vstack([_window_mean(c, _ASI_WINDOW_S, sample_rate_hz) for c in acc])
    return float(np.max(_asi_of(means)))


@dataclass(frozen=True)
class ThivCheck:
    """THIV (km/h), impact time (s, in the time base of ``t_s``) and wall; None: no impact."""

    thiv_kmh: float | None
    t_impact_s: float | None
    wall: str | None


_WALLS = ("front", "rear", "left", "right")


def thiv(t_s: ArrayLike, ax: ArrayLike, ay: ArrayLike, yaw_rate_radps: ArrayLike | None, *,
         t0_s: float = 0.0) -> ThivCheck:
    """THIV by the flail-space model, integrated in the vehicle frame.

    The head starts at the centre of gravity with the vehicle's velocity, at the first sample at
    or after ``t0_s``. State: p, the head's position relative to the centre of gravity, and w,
    its velocity relative to the centre of gravity seen in the ground frame, both in vehicle
    axes. The head moves freely, so in a frame that turns at r:

        ṗ = w − r × p        ẇ = −a − r × w

    No yaw acceleration is needed. dp/dt is the velocity relative to the interior; THIV is its
    magnitude when |p_x| reaches 0.6 m or |p_y| reaches 0.3 m. The initial velocity of the
    vehicle cancels: only relative motion enters.
    """
    t = np.asarray(t_s, dtype=float)
    a_x = np.asarray(ax, dtype=float)
    a_y = np.asarray(ay, dtype=float)
    r = np.zeros_like(t) if yaw_rate_radps is None else np.asarray(yaw_rate_radps, dtype=float)
    i0 = int(np.searchsorted(t, t0_s, side="left"))
    t, a_x, a_y, r = t[i0:], a_x[i0:], a_y[i0:], r[i0:]
    if t.size < 2:
        raise ValueError("fewer than 2 samples after t0_s")

    def rhs(tt: float, s: np.ndarray) -> np.ndarray:
        px, py, wx, wy = s
        rr = np.interp(tt, t, r)
        return np.array([wx + rr * py, wy - rr * px,
                         -np.interp(tt, t, a_x) + rr * wy, -np.interp(tt, t, a_y) - rr * wx])

    def event(coord: int, bound: float):  # noqa: ANN202 - solve_ivp's event protocol
        def f(tt: float, s: np.ndarray) -> float:
            return s[coord] - bound
        f.terminal = True  # type: ignore[attr-defined]
        return f

    events = [event(0, _FLAIL_X_M), event(0, -_FLAIL_X_M),
              event(1, _FLAIL_Y_M), event(1, -_FLAIL_Y_M)]
    dt = float(np.median(np.diff(t)))
    sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(4), method="DOP853", events=events,
                    rtol=1e-9, atol=1e-12, max_step=dt)
    hits = [(float(te[0]), k) for k, te in enumerate(sol.t_events) if te.size]
    if not hits:
        return ThivCheck(None, None, None)
    t_hit, k = min(hits)
    px, py, wx, wy = sol.y_events[k][0]
    rr = float(np.interp(t_hit, t, r))
    u = np.hypot(wx + rr * py, wy - rr * px)
    return ThivCheck(float(u) * _KMH_PER_MPS, t_hit, _WALLS[k])


def phd_g(t_s: ArrayLike, ax: ArrayLike, ay: ArrayLike, t_impact_s: float | None, *,
          sample_rate_hz: float) -> float | None:
    """max 10 ms moving mean of sqrt(ax² + ay²) over windows starting at t >= t_impact_s, g."""
    if t_impact_s is None:
        return None
    t = np.asarray(t_s, dtype=float)
    res = np.hypot(np.asarray(ax, dtype=float), np.asarray(ay, dtype=float))
    means = _window_mean(res, _PHD_WINDOW_S, sample_rate_hz)
    starts = t[: means.size]
    after = starts >= t_impact_s
    return float(np.max(means[after])) / G if np.any(after) else None


def severity_check(t_s: ArrayLike, ax: ArrayLike, ay: ArrayLike, az: ArrayLike | None,
                   yaw_rate_radps: ArrayLike | None, *, sample_rate_hz: float,
                   contact_time_s: float) -> dict[str, float | str | None]:
    """ASI (2010, 1998), THIV and PHD of one test; times from contact, like the report."""
    t = np.asarray(t_s, dtype=float) - float(contact_time_s)
    th = thiv(t, ax, ay, yaw_rate_radps, t0_s=0.0)
    t_hit = th.t_impact_s
    return {
        "asi_2010": asi_2010(ax, ay, az, sample_rate_hz=sample_rate_hz),
        "asi_1998": asi_1998(ax, ay, az, sample_rate_hz=sample_rate_hz),
        "thiv_kmh": th.thiv_kmh,
        "t_head_impact_s": t_hit,
        "head_impact_wall": th.wall,
        "phd_g": phd_g(t, ax, ay, t_hit, sample_rate_hz=sample_rate_hz),
    }
