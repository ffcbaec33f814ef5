"""The record's own noise level sigma(t), from rest segments and the residual's high band."""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import uniform_filter1d

from crash_pipeline.core.butterworth import butter2, filtfilt
from crash_pipeline.core.diagnosis.data import Noise
from crash_pipeline.core.diagnosis.problem import FitProblem
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G

#: the crash-phase sigma's cap, a multiple of its median over the pulse
CRASH_CAP = 2.0


def estimate_noise(p: FitProblem, baseline_m60: np.ndarray, baseline_m180: np.ndarray,
                   rest_threshold_g: float = 0.5, band_hz: float = 30.0,
                   crash_cap: float | None = CRASH_CAP) -> Noise:
    """sigma(t) from the data: rest segments and the > 30 Hz band of the baseline residual,
    in the crash at most ``crash_cap`` times its median over the pulse (None: uncapped)."""
    t, fs = p.t, p.fs
    r60 = p.a60 - baseline_m60
    hp = filtfilt(*butter2(band_hz, fs, "high"), r60)
    win = max(3, int(round(0.02 * fs)))
    local = np.sqrt(uniform_filter1d(hp * hp, win, mode="nearest"))
    cfc_band = 100.0 if p.data.comparison_cfc == 60 else 5.0 / 3.0 * p.data.comparison_cfc
    scale = math.sqrt(cfc_band / max(cfc_band - band_hz, 1.0))
    # rest: far enough from the contact for the filter's reach, and where nothing acts
    quiet = (np.abs(uniform_filter1d(p.a60, win, mode="nearest")) < rest_threshold_g * G)
    pulse_end = pulse_end_s(t, p.a180, baseline_m60, rest_threshold_g)
    rest = ((t < -0.008) | (t > pulse_end + 0.02)) & quiet
    if np.count_nonzero(rest) > 50:
        seg = p.a60[rest]
        sigma_rest = float(np.std(seg - uniform_filter1d(seg, win, mode="nearest")))
        method = "rest segments (pre-trigger and post-crash) + >30 Hz band of the residual"
    else:
        sigma_rest = float(np.percentile(local, 5)) * scale
        method = "no rest segment: >30 Hz band of the residual only"
    sigma_rest = max(sigma_rest, 1e-3)
    crash = scale * local
    in_crash = (t >= 0.0) & (np.abs(p.a60) > G) & ~rest       # the record's own pulse
    med = float(np.median(crash[in_crash])) if np.any(in_crash) else math.nan
    if math.isfinite(med) and crash_cap is not None:
        # the high band of the baseline's residual also holds the baseline's own misfit
        # (a shifted onset, a missed peak): uncapped, a large misfit would raise sigma where
        # it is and so hide the very evidence that could explain it
        crash = np.minimum(crash, crash_cap * med)
    sigma = np.sqrt(sigma_rest ** 2 + np.where(rest, 0.0, crash) ** 2)
    corr = max(1.0, fs / (2.0 * cfc_band) / p.dec)
    n = int(p.idx.size)
    return Noise(sigma_mps2=sigma, sigma_rest_mps2=sigma_rest, sigma_crash_median_mps2=med,
                 corr_samples=corr, n=n, n_eff=n / corr, method=method)


def pulse_end_s(t: np.ndarray, a: np.ndarray, model: np.ndarray, thr_g: float) -> float:
    """Last time either the data or the model has |a| above ``thr_g`` (smoothed 5 ms)."""
    dt = float(np.median(np.diff(t)))
    w = max(1, int(round(0.005 / dt)))
    act = (np.abs(uniform_filter1d(a, w)) > thr_g * G) | (np.abs(model) > thr_g * G)
    idx = np.flatnonzero(act & (t >= 0.0))
    return float(t[idx[-1]]) if idx.size else 0.0

