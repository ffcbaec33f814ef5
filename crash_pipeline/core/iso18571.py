"""ISO/TS 18571 objective rating of a comparison curve C against a reference curve T.

numpy, the DTW's loop in C (see the end of this text). ``iso18571_rating`` returns the
corridor (Z), phase (E_P), magnitude (E_M) and slope (E_S) scores and the overall rating
R = 0.4 Z + 0.2 E_P + 0.2 E_M + 0.2 E_S.

Definitions (ISO/TS 18571:2024; the same structure as ed. 1, 2014). The details that the
standard leaves to the text follow the openvt / VSI TU Graz reference implementation
(PyPI ``objective-rating-metrics`` 1.3), which is reported to reproduce the standard's annex
cases within 0.001; ``benchmarks/bench_iso18571.py`` compares the two.

Evaluation interval and sampling
    The interval of evaluation is [t_start_s, t_end_s], in seconds from the first sample
    (default: the whole record). The standard rates curves sampled at 10 kHz, so by default
    both curves are linearly interpolated onto a 10 kHz grid starting at t_start_s
    (``resample_hz=None`` rates the samples as given). N is the number of samples rated and
    the duration is N / rate (N sample intervals).

Corridor Z (on the unshifted curves)
    delta_i = a0 max|T|, delta_o = b0 max|T| (a0 = 0.05, b0 = 0.5). Per sample d = |T - C|:
    1 if d < delta_i, 0 if d > delta_o, else ((delta_o - d) / (delta_o - delta_i))^kz
    (kz = 2). Z is the mean over the N samples.

Phase E_P
    For integer shifts m = 0 .. floor(0.2 N) the Pearson correlation of the overlapping parts,
    rho_L(m) = corr(T[0:N-m], C[m:N]) (C late) and rho_R(m) = corr(T[m:N], C[0:N-m])
    (C early). The shift n is the one with the largest rho, ties (within 1e-12, i.e.
    rounding) going to the smaller shift and, at equal shift, to rho_L (the standard's
    rule). With eps_P* N = 0.2 N:
    E_P = 1 if n = 0, 0 if n >= 0.2 N, else ((0.2 N - n) / (0.2 N))^kp (kp = 1), i.e.
    ((eps_P* - eps_P) / eps_P*)^kp with eps_P = n / N = shift / duration. The truncated curves
    T_s, C_s (length L = N - n) feed magnitude and slope.

Magnitude E_M
    Dynamic time warping of C_s against T_s: local cost (C_i - T_j)^2, steps (1, 0), (0, 1)
    and (1, 1) of weight 1, Sakoe-Chiba band |i - j| <= ceil(0.1 L) - 1 (the reference
    implementation's window of 10 % of L), path traced back from (L-1, L-1) preferring, at
    equal accumulated cost, the step from (i-1, j), then (i, j-1), then (i-1, j-1).
    eps_M = ||C_w - T_w||_1 / ||T_w||_1 over the warped (path) samples;
    E_M = ((eps_M* - eps_M) / eps_M*)^km, eps_M* = 0.5, km = 1, and 0 if eps_M > eps_M*.

Slope E_S
    Derivatives of T_s and C_s by central differences (one-sided at the two end points,
    ``numpy.gradient``), each smoothed by a centred 9-point moving average; the first and last
    four points use centred averages over 1, 3, 5 and 7 points. eps_S = ||C' - T'||_1 /
    ||T'||_1; E_S = ((eps_S* - eps_S) / eps_S*)^ks, eps_S* = 2, ks = 1, and 0 beyond eps_S*.
    (Unsure: the brief recalled forward differences; the reference implementation uses central
    differences. The sampling step cancels in the ratio either way.)

Degenerate cases: where a norm of the reference part is 0 (a flat reference derivative, or a
reference that is zero after the shift) the score is 1 if the comparison matches exactly and
0 otherwise. Shifts whose correlation is undefined (a constant overlap) are never chosen; if
none is defined the shift is 0.

The DTW is banded and runs over anti-diagonals: O(L * band) time, int8 back-pointers of size
about 2 L x band (20 MB for L = 10 000), where a dense DTW needs L x L floats. Its loop runs in
C (core/native/dtw.c, the same floats); the numpy form stays the reference
(``CRASH_PIPELINE_NATIVE=0``).
"""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass

import numpy as np

from crash_pipeline.core.native import as_double_ptr, kernel
from crash_pipeline.errors import CrashInputError

__all__ = [
    "ISO18571Rating",
    "iso18571_rating",
    "corridor_score",
    "phase_shift_samples",
    "banded_dtw",
    "smoothed_derivative",
]

STANDARD_RATE_HZ = 10_000.0
A0_INNER = 0.05
B0_OUTER = 0.5
KZ = 2.0
EPS_P_ALLOWED = 0.2
KP = 1.0
EPS_M_ALLOWED = 0.5
KM = 1.0
EPS_S_ALLOWED = 2.0
KS = 1.0
DTW_WINDOW_FRACTION = 0.1
WEIGHTS = (0.4, 0.2, 0.2, 0.2)  # corridor, phase, magnitude, slope
MIN_SAMPLES = 20

_WHERE = "iso18571_rating"


@dataclass(frozen=True)
class ISO18571Rating:
    """The ISO/TS 18571 scores (each in [0, 1]) and the phase shift removed (s, + = C late)."""

    overall: float
    corridor: float
    phase: float
    magnitude: float
    slope: float
    phase_shift_s: float

    @property
    def grade(self) -> str:
        """'excellent' (> 0.94), 'good' (> 0.80), 'fair' (> 0.58) or 'poor'."""
        if self.overall > 0.94:
            return "excellent"
        if self.overall > 0.80:
            return "good"
        if self.overall > 0.58:
            return "fair"
        return "poor"


# --------------------------------------------------------------------------- sub-scores


def corridor_score(
    reference: np.ndarray,
    comparison: np.ndarray,
    a0: float = A0_INNER,
    b0: float = B0_OUTER,
    kz: float = KZ,
) -> float:
    """Corridor score Z of equal-length curves (reference not all zero)."""
    t = np.asarray(reference, dtype=float)
    c = np.asarray(comparison, dtype=float)
    t_norm = float(np.max(np.abs(t)))
    inner = a0 * t_norm
    outer = b0 * t_norm
    d = np.abs(t - c)
    scores = np.clip((outer - d) / (outer - inner), 0.0, 1.0) ** kz
    scores[d < inner] = 1.0
    scores[d > outer] = 0.0
    return float(np.mean(scores))


def _pearson_exact(a: np.ndarray, b: np.ndarray) -> float:
    a = a - a.mean()
    b = b - b.mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    if den == 0.0:
        return -math.inf
    return float(a @ b) / den


def phase_shift_samples(
    reference: np.ndarray, comparison: np.ndarray, max_shift: int
) -> tuple[int, float]:
    """Signed shift (samples, + = C late) maximising the Pearson correlation, and that rho.

    All shifts 0 .. max_shift in both directions are scored at once (prefix sums and one FFT
    cross-correlation); the near-best ones are re-scored directly and the standard's tie rule
    (smaller shift first, then C-late first) picks among them.
    """
    t = np.asarray(reference, dtype=float)
    c = np.asarray(comparison, dtype=float)
    n = t.size
    max_shift = int(min(max_shift, n - 2))
    # Pearson is invariant to an affine map of either curve: condition the sums.
    t = t - t.mean()
    c = c - c.mean()
    t = t / (np.max(np.abs(t)) or 1.0)
    c = c / (np.max(np.abs(c)) or 1.0)

    m = np.arange(max_shift + 1)
    cnt = (n - m).astype(float)
    z = np.zeros(1)
    st, st2 = np.concatenate((z, np.cumsum(t))), np.concatenate((z, np.cumsum(t * t)))
    sc, sc2 = np.concatenate((z, np.cumsum(c))), np.concatenate((z, np.cumsum(c * c)))
    nfft = 1 << int(2 * n - 1).bit_length()
    xc = np.fft.irfft(np.fft.rfft(c, nfft) * np.conj(np.fft.rfft(t, nfft)), nfft)
    # late (left): T[0:n-m] with C[m:n]; early (right): T[m:n] with C[0:n-m]
    sab_late = xc[m]
    sab_early = xc[(nfft - m) % nfft]

    def rho(sa, saa, sb, sbb, sab):
        # per-sample variances of the two overlaps (curves scaled to max |.| = 1); below
        # 1e-12 the prefix-sum difference is not trustworthy, so those shifts are left to
        # the exact fallback below
        var_a = (cnt * saa - sa * sa) / cnt**2
        var_b = (cnt * sbb - sb * sb) / cnt**2
        with np.errstate(invalid="ignore", divide="ignore"):
            r = (sab / cnt - sa * sb / cnt**2) / np.sqrt(var_a * var_b)
        return np.where((var_a > 1e-12) & (var_b > 1e-12), r, -np.inf)

    r_late = rho(st[n - m], st2[n - m], sc[n] - sc[m], sc2[n] - sc2[m], sab_late)
    r_early = rho(st[n] - st[m], st2[n] - st2[m], sc[n - m], sc2[n - m], sab_early)
    best = max(float(np.max(r_late)), float(np.max(r_early)))
    if math.isfinite(best):
        tol = 1e-9
        candidates = sorted(
            set(np.flatnonzero(r_late >= best - tol).tolist())
            | set(np.flatnonzero(r_early >= best - tol).tolist())
        )
    else:  # (near-)constant overlaps everywhere: score every shift exactly
        candidates = list(range(max_shift + 1))
    ref = np.asarray(reference, dtype=float)
    cmp_ = np.asarray(comparison, dtype=float)
    best_shift, best_rho = 0, -math.inf
    for k in candidates:
        if k == 0:
            options = [(0, _pearson_exact(ref, cmp_))]
        else:
            options = [
                (k, _pearson_exact(ref[:-k], cmp_[k:])),
                (-k, _pearson_exact(ref[k:], cmp_[:-k])),
            ]
        for shift, r in options:
            # a gain below 1e-12 is rounding, not a better fit: keep the earlier option
            if r > best_rho + 1e-12:
                best_shift, best_rho = shift, r
    if not math.isfinite(best_rho):
        return 0, math.nan
    return best_shift, best_rho


def banded_dtw(x: np.ndarray, y: np.ndarray, band: int) -> tuple[np.ndarray, np.ndarray, float]:
    """DTW of equal-length x (rows i) and y (columns j) inside the band |i - j| <= band.

    Local cost (x_i - y_j)^2, steps (1,0), (0,1), (1,1) of weight 1. Returns the path as index
    arrays (i, j) from (0, 0) to (L-1, L-1) and the accumulated cost. At equal accumulated
    cost the predecessor (i-1, j) wins over (i, j-1), which wins over (i-1, j-1).
    """
    x = np.ascontiguousarray(x, dtype=float)
    y = np.ascontiguousarray(y, dtype=float)
    n = x.size
    if x.ndim != 1 or y.shape != x.shape or n == 0:
        raise ValueError("banded_dtw needs two non-empty curves of equal length")
    band = int(max(0, min(band, n - 1)))
    lib = kernel("dtw")
    # the kernel's minima assume no NaN: non-finite curves take the reference
    if lib is not None and np.isfinite(x).all() and np.isfinite(y).all():
        result = _banded_dtw_native(lib, x, y, band)
        if result is not None:
            return result
    return _banded_dtw_reference(x, y, band)


_INT8_P = ctypes.POINTER(ctypes.c_int8)
_INT64_P = ctypes.POINTER(ctypes.c_int64)


def _banded_dtw_native(
    lib: ctypes.CDLL, x: np.ndarray, y: np.ndarray, band: int
) -> tuple[np.ndarray, np.ndarray, float] | None:
    """``_banded_dtw_reference`` in C (core/native/dtw.c) for finite curves; None if the
    trace-back left the band (a cost overflowed to inf), where the reference decides."""
    n = x.size
    n_diag = 2 * n - 1
    dirs = np.empty((n_diag, band + 1), dtype=np.int8)
    los = np.empty(n_diag, dtype=np.int64)
    bufs = np.empty(3 * (n + 2))
    path_i = np.empty(n_diag, dtype=np.int64)
    path_j = np.empty(n_diag, dtype=np.int64)
    total = ctypes.c_double()
    length = lib.banded_dtw(
        as_double_ptr(x), as_double_ptr(y), ctypes.c_int64(n), ctypes.c_int64(band),
        dirs.ctypes.data_as(_INT8_P), los.ctypes.data_as(_INT64_P), as_double_ptr(bufs),
        path_i.ctypes.data_as(_INT64_P), path_j.ctypes.data_as(_INT64_P), ctypes.byref(total),
    )
    if length < 0:
        return None
    return path_i[length - 1 :: -1].copy(), path_j[length - 1 :: -1].copy(), total.value


def _banded_dtw_reference(
    x: np.ndarray, y: np.ndarray, band: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """``banded_dtw`` by numpy, one anti-diagonal at a time (band already clipped)."""
    n = x.size
    n_diag = 2 * n - 1
    dirs = np.empty((n_diag, band + 1), dtype=np.int8)
    los = np.empty(n_diag, dtype=np.int64)
    # buffers hold one anti-diagonal each, row i at index i + 1; index 0 (row -1) stays inf
    bufs = [np.full(n + 2, np.inf) for _ in range(3)]
    ranges = [(1, 0), (1, 0), (1, 0)]  # last written (lo, hi) per buffer
    y_rev = y[::-1]  # y[k - i] == y_rev[n - 1 - k + i]
    for k in range(n_diag):
        lo = max(0, k - (n - 1), (k - band + 1) // 2)
        hi = min(n - 1, k, (k + band) // 2)
        cur = bufs[k % 3]
        prev1 = bufs[(k - 1) % 3]
        prev2 = bufs[(k - 2) % 3]
        old_lo, old_hi = ranges[k % 3]
        cur[old_lo + 1 : old_hi + 2] = np.inf
        off = n - 1 - k
        cost = x[lo : hi + 1] - y_rev[off + lo : off + hi + 1]
        cost *= cost
        los[k] = lo
        if k == 0:
            cur[1] = cost[0]
            dirs[0, 0] = 2
        else:
            v = prev1[lo : hi + 1]
            h = prev1[lo + 1 : hi + 2]
            d = prev2[lo : hi + 1]
            best = np.minimum(np.minimum(v, h), d)
            cur[lo + 1 : hi + 2] = best + cost
            dirs[k, : hi - lo + 1] = np.where(v == best, 0, 2 - (h == best))
        ranges[k % 3] = (lo, hi)
    total = float(bufs[(n_diag - 1) % 3][n])

    path_i = np.empty(2 * n - 1, dtype=np.int64)
    path_j = np.empty(2 * n - 1, dtype=np.int64)
    i = j = n - 1
    p = 0
    path_i[0] = i
    path_j[0] = j
    while i or j:
        step = dirs[i + j, i - los[i + j]]
        if step == 0:
            i -= 1
        elif step == 1:
            j -= 1
        else:
            i -= 1
            j -= 1
        p += 1
        path_i[p] = i
        path_j[p] = j
    return path_i[p::-1].copy(), path_j[p::-1].copy(), total


def smoothed_derivative(x: np.ndarray, sample_rate_hz: float = 1.0) -> np.ndarray:
    """Central-difference derivative with the standard's centred 9-point moving average.

    The first and last four points are averaged over centred windows of 1, 3, 5 and 7 points.
    Needs at least 9 samples.
    """
    g = np.gradient(np.asarray(x, dtype=float)) * sample_rate_hz
    n = g.size
    if n < 9:
        raise ValueError("smoothed_derivative needs at least 9 samples")
    out = np.empty(n)
    cs = np.concatenate(([0.0], np.cumsum(g)))
    out[4:-4] = (cs[9:] - cs[:-9]) / 9.0
    for idx, width in enumerate((1, 3, 5, 7)):
        out[idx] = g[:width].mean()
        out[n - 1 - idx] = g[n - width :].mean()
    return out


def _error_score(err_num: float, err_den: float, allowed: float, exponent: float) -> float:
    if err_den == 0.0:
        return 1.0 if err_num == 0.0 else 0.0
    eps = err_num / err_den
    if eps >= allowed:
        return 0.0
    return ((allowed - eps) / allowed) ** exponent


# --------------------------------------------------------------------------- input handling


def _fail(what: str) -> None:
    raise CrashInputError(_WHERE, what)


def _evaluation_curves(
    reference, comparison, sample_rate_hz, t_start_s, t_end_s, resample_hz
) -> tuple[np.ndarray, np.ndarray, float]:
    t = np.asarray(reference, dtype=float)
    c = np.asarray(comparison, dtype=float)
    if t.ndim != 1 or c.ndim != 1:
        _fail(f"reference and comparison must be 1-D arrays (got shapes {t.shape}, {c.shape})")
    if t.size != c.size:
        _fail(f"reference and comparison differ in length ({t.size} vs {c.size} samples)")
    if not (isinstance(sample_rate_hz, (int, float)) and math.isfinite(sample_rate_hz)):
        _fail(f"sample_rate_hz must be a finite number (got {sample_rate_hz!r})")
    if sample_rate_hz <= 0:
        _fail(f"sample_rate_hz must be > 0 (got {sample_rate_hz})")
    if resample_hz is not None and not (math.isfinite(resample_hz) and resample_hz > 0):
        _fail(f"resample_hz must be > 0 or None (got {resample_hz!r})")
    if not np.all(np.isfinite(t)):
        _fail("reference contains non-finite samples (NaN or inf)")
    if not np.all(np.isfinite(c)):
        _fail("comparison contains non-finite samples (NaN or inf)")
    n = t.size
    if n < MIN_SAMPLES:
        _fail(f"need at least {MIN_SAMPLES} samples (got {n})")
    fs = float(sample_rate_hz)
    t_last = (n - 1) / fs
    start = 0.0 if t_start_s is None else float(t_start_s)
    end = t_last if t_end_s is None else float(t_end_s)
    tol = 1e-9 / fs
    if not (math.isfinite(start) and math.isfinite(end)):
        _fail("t_start_s and t_end_s must be finite")
    if start < -tol or end > t_last + tol:
        _fail(
            f"interval of evaluation [{start:g}, {end:g}] s is outside the record [0, {t_last:g}] s"
        )
    if end <= start:
        _fail(f"t_end_s ({end:g}) must be greater than t_start_s ({start:g})")

    if resample_hz is None or math.isclose(resample_hz, fs, rel_tol=1e-9):
        i0 = max(0, math.ceil(start * fs - 1e-6))
        i1 = min(n - 1, math.floor(end * fs + 1e-6))
        t_eval, c_eval, rate = t[i0 : i1 + 1], c[i0 : i1 + 1], fs
    else:
        rate = float(resample_hz)
        count = math.floor((end - start) * rate + 1e-6) + 1
        grid = start + np.arange(count) / rate
        grid = np.minimum(grid, t_last)
        times = np.arange(n) / fs
        t_eval, c_eval = np.interp(grid, times, t), np.interp(grid, times, c)
    if t_eval.size < MIN_SAMPLES:
        _fail(f"interval of evaluation holds {t_eval.size} samples; need at least {MIN_SAMPLES}")
    if not np.any(t_eval != 0.0):
        _fail("reference is all zero in the interval of evaluation; it cannot be rated against")
    return t_eval, c_eval, rate


# --------------------------------------------------------------------------- rating


def iso18571_rating(
    reference,
    comparison,
    sample_rate_hz: float,
    *,
    t_start_s: float | None = None,
    t_end_s: float | None = None,
    resample_hz: float | None = STANDARD_RATE_HZ,
) -> ISO18571Rating:
    """Rate ``comparison`` (C, e.g. a model) against ``reference`` (T, e.g. the test).

    Both are 1-D arrays of equal length sampled at ``sample_rate_hz``, sample 0 at t = 0 s.
    ``t_start_s``/``t_end_s`` bound the interval of evaluation (rate the crash event window,
    not a whole record); by default the curves are interpolated to the standard's 10 kHz.
    Raises CrashInputError (a ValueError) for unequal lengths, non-finite samples, a window
    outside the record or with fewer than 20 samples, or an all-zero reference.
    """
    t, c, rate = _evaluation_curves(
        reference, comparison, sample_rate_hz, t_start_s, t_end_s, resample_hz
    )
    n = t.size

    z = corridor_score(t, c)

    max_shift = int(math.floor(n * EPS_P_ALLOWED))
    shift, _ = phase_shift_samples(t, c, max_shift)
    s = abs(shift)
    allowed = n * EPS_P_ALLOWED
    if s == 0:
        e_p = 1.0
    elif s >= allowed:
        e_p = 0.0
    else:
        e_p = ((allowed - s) / allowed) ** KP
    if shift > 0:  # C late: T[0:n-s] with C[s:n]
        t_s, c_s = t[: n - s], c[s:]
    elif shift < 0:
        t_s, c_s = t[s:], c[: n - s]
    else:
        t_s, c_s = t, c

    length = t_s.size
    band = math.ceil(DTW_WINDOW_FRACTION * length) - 1
    pi, pj = banded_dtw(c_s, t_s, band)[:2]
    c_w, t_w = c_s[pi], t_s[pj]
    e_m = _error_score(
        float(np.sum(np.abs(c_w - t_w))), float(np.sum(np.abs(t_w))), EPS_M_ALLOWED, KM
    )

    dt_s = smoothed_derivative(t_s, rate)
    dc_s = smoothed_derivative(c_s, rate)
    e_s = _error_score(
        float(np.sum(np.abs(dc_s - dt_s))), float(np.sum(np.abs(dt_s))), EPS_S_ALLOWED, KS
    )

    wz, wp, wm, ws = WEIGHTS
    overall = wz * z + wp * e_p + wm * e_m + ws * e_s
    return ISO18571Rating(
        overall=float(overall),
        corridor=float(z),
        phase=float(e_p),
        magnitude=float(e_m),
        slope=float(e_s),
        phase_shift_s=shift / rate,
    )
