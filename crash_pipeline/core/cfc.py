"""ISO 6487:2002 channel frequency class (CFC) filters, whole-record and streaming.

The filter is the one of ISO 6487:2002 Annex A (normative), "Butterworth four-pole phaseless
digital filter (including initial-condition treatment)": a 2-pole bilinear Butterworth low-pass
run forward and then backward over the record, after extending the record at both ends by an
anti-symmetric reflection, with the Annex's own start values for each pass.

Public API
----------
``cfc_filter``             whole record, any shape, along one axis (the Annex algorithm, vectorised)
``StreamingCFC``           the same filter fed block by block (module cfc_streaming), for nodes
``cfc_coefficients``       the Annex A coefficients ``(b, a)`` in SciPy's convention
``cfc_frequency_response`` two-pass gain in dB at given frequencies
``iso6487_corridor``       Figure 1 frequency-response limits (lower, upper) in dB
``corridor_violations``    where the digital filter leaves the corridor at a sample rate
``CFC_DESIGN_HZ``          design frequency F-6dB per class; ``CFC_F3DB_HZ``; ``CFC_CORRIDOR_HZ``
``CFCWarning``             the warning category of this module

All frequencies are in Hz, sample rates in Hz (samples per second); the samples keep their unit.
"""

from __future__ import annotations

import ctypes
import math
import warnings
from functools import lru_cache
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
from numpy.polynomial.polynomial import polyval
from numpy.typing import ArrayLike

from crash_pipeline.core.native import as_double_ptr, kernel

__all__ = [
    "CFC_CORRIDOR_HZ",
    "CFC_DESIGN_HZ",
    "CFC_F3DB_HZ",
    "CFCFilter",
    "CFCWarning",
    "CorridorViolation",
    "StreamingCFC",
    "cfc_coefficients",
    "cfc_filter",
    "cfc_frequency_response",
    "corridor_violations",
    "iso6487_corridor",
]


class CFCWarning(UserWarning):
    """A CFC filter was run where ISO 6487 does not vouch for it.

    Raised (as a warning) when the sample rate is below 10·F_H (ISO 6487:2002 Annex B.2.2.1)
    or when the digital filter's response leaves the Figure 1 corridor at the sample rate used.
    """


# F-3dB of the Annex A filter. ISO 6487 Annex A gives 100 Hz (CFC 60) and 300 Hz (CFC 180),
# i.e. 5/3·CFC. The Annex gives no values for CFC 600/1000 (it calls its algorithm unsuitable
# there); we keep the same 5/3·CFC rule, i.e. 1000 Hz and 1666.7 Hz, and check the result
# against the Figure 1 corridor at the sample rate used instead (see ``cfc_filter``).
CFC_F3DB_HZ = MappingProxyType({60: 100.0, 180: 300.0, 600: 1000.0, 1000: 5000.0 / 3.0})

# Design frequency F-6dB = 1.25·F-3dB (Annex A, "Variables used"): 25/12·CFC ≈ 2.0833·CFC.
CFC_DESIGN_HZ = MappingProxyType({c: 1.25 * f for c, f in CFC_F3DB_HZ.items()})

# (F_H, F_N) of the corridor. CFC 600/1000: ISO 6487 Figure 1 table. CFC 60/180: the figure's
# table in the seed lists only 600/1000, so the SAE J211-1 values F_H = CFC, F_N = 100/300 Hz.
CFC_CORRIDOR_HZ = MappingProxyType(
    {60: (60.0, 100.0), 180: (180.0, 300.0), 600: (600.0, 1000.0), 1000: (1000.0, 1650.0)}
)

# Figure 1 legend g: the upper limit never goes below -40 dB.
_FLOOR_DB = -40.0
# Lowest frequency of the corridor (F_L <= 0.1 Hz in Figure 1's table).
_F_L_HZ = 0.1
# Records shorter than this cannot be filtered the Annex's way: its start values are means of
# 10 extended samples and the extended table holds N + 2·min(100, N-1) = 3N - 2 of them.
MIN_SAMPLES = 4


# --------------------------------------------------------------------------------------------
# design
# --------------------------------------------------------------------------------------------
def _check_rate_and_class(sample_rate_hz: float, cfc: int) -> float:
    """Validate the inputs and return the design frequency F-6dB (Hz)."""
    if isinstance(cfc, bool) or cfc not in CFC_DESIGN_HZ:
        raise ValueError(f"unknown channel frequency class {cfc!r}; expected one of 60, 180, "
                         "600, 1000 (ISO 6487:2002)")
    fs = float(sample_rate_hz)
    if not math.isfinite(fs) or fs <= 0.0:
        raise ValueError(f"sample_rate_hz must be a positive finite number, got {sample_rate_hz!r}")
    f6 = CFC_DESIGN_HZ[cfc]
    if f6 >= 0.5 * fs:
        # The bilinear pre-warp tan(pi·F6/fs) is infinite at Nyquist and negative beyond: no
        # low-pass exists there.
        raise ValueError(f"CFC {cfc}: design frequency {f6:.1f} Hz is not below the Nyquist "
                         f"frequency {0.5 * fs:.1f} Hz of sample rate {fs:.1f} Hz")
    return f6


def cfc_coefficients(sample_rate_hz: float, cfc: int) -> tuple[np.ndarray, np.ndarray]:
    """Annex A 2-pole Butterworth coefficients as ``(b, a)`` in SciPy's convention.

    ISO 6487:2002 Annex A ("compute filter coefficients"), with T = 1/fs and F6 = F-6dB::

        Wa = tan(pi·F6·T)                # sin(Wd·T/2)/cos(Wd·T/2), Wd = 2·pi·F6
        b0 = Wa² / (1 + √2·Wa + Wa²),  b1 = 2·b0,  b2 = b0
        a1 = -2·(Wa² - 1) / (1 + √2·Wa + Wa²)
        a2 = (-1 + √2·Wa - Wa²) / (1 + √2·Wa + Wa²)

    The Annex writes the recursion as ``y = b·x + a1·y[-1] + a2·y[-2]``; SciPy's ``lfilter``
    uses ``a[0]·y = b·x - a[1]·y[-1] - a[2]·y[-2]``, so ``a = [1, -a1, -a2]``. (This equals
    ``scipy.signal.butter(2, F6, fs=fs)`` to rounding.) The Annex's ``Pi = 3,141592654`` is
    the printed rounding of π; ``math.pi`` is used (the difference moves outputs by ~1e-10).

    Raises ``ValueError`` for an unknown class or a design frequency at or above Nyquist.
    """
    f6 = _check_rate_and_class(sample_rate_hz, cfc)
    return annex_a_section(f6, sample_rate_hz)


def annex_a_section(f6_hz: float, sample_rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """The Annex A design above for a given -6 dB frequency ``f6_hz`` (any, not only a CFC
    class's: ``core.butterworth`` designs its low-pass with it); unchecked."""
    wa = math.tan(math.pi * float(f6_hz) / float(sample_rate_hz))
    den = 1.0 + math.sqrt(2.0) * wa + wa * wa
    b0 = wa * wa / den
    a1 = -2.0 * (wa * wa - 1.0) / den
    a2 = (-1.0 + math.sqrt(2.0) * wa - wa * wa) / den
    return np.array([b0, 2.0 * b0, b0]), np.array([1.0, -a1, -a2])


def _n_add_points(sample_rate_hz: float, n_samples: int | None) -> int:
    """Annex A ``NumberOfAddPoints = min(max(0.01/T, 100), NumberOfSamples - 1)``.

    ``0.01/T`` is truncated to an integer (the Annex stores it in an index variable), but
    round-safe: a value within 1e-9 of an integer (12500 Hz gives 124.99999999999999 in
    binary floating point) counts as that integer. ``n_samples=None`` leaves out the N - 1 cap
    (the streaming filter does not know N in advance).
    """
    v = 0.01 * float(sample_rate_hz)
    r = round(v)
    k = int(r) if abs(v - r) <= 1e-9 * max(1.0, v) else math.floor(v)
    k = max(k, 100)
    return k if n_samples is None else min(k, n_samples - 1)


def _df2t_state(b: np.ndarray, a: np.ndarray, x1, x2, y1, y2) -> np.ndarray:
    """``lfilter`` state (direct form II transposed) for given past inputs and outputs.

    ``x1, x2`` are x[n-1], x[n-2] and ``y1, y2`` are y[n-1], y[n-2] before the first sample
    fed; each may be a scalar or an array over channels. Same as ``scipy.signal.lfiltic`` but
    vectorised over channels (``lfiltic`` is 1-D only). Result shape: ``(..., 2)``.
    """
    z0 = b[1] * x1 + b[2] * x2 - a[1] * y1 - a[2] * y2
    z1 = b[2] * x1 - a[2] * y1
    out = np.empty(np.broadcast_shapes(np.shape(z0), np.shape(z1)) + (2,))
    out[..., 0] = z0
    out[..., 1] = z1
    return out


def second_order_filter(b: np.ndarray, a: np.ndarray, x: np.ndarray, zi: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.signal.lfilter(b, a, x, axis=-1, zi=zi)`` for one second-order section with
    ``a[0] = 1`` on (channels, N) samples: the same floats, from the compiled loop of
    ``core/native/biquad.c`` when it is built (lfilter's recursion statement for statement;
    lfilter's per-call overhead is most of the cost of a short record), else from lfilter."""
    lib = kernel("biquad") if len(b) == 3 and len(a) == 3 and a[0] == 1.0 else None
    if lib is None:
        # imported here: scipy.signal costs a process ~1.5 s to import
        from scipy.signal import lfilter

        return lfilter(b, a, x, axis=-1, zi=zi)
    xc = np.ascontiguousarray(x, dtype=np.float64)
    rows, n = xc.shape
    y = np.empty((rows, n))
    z = np.array(np.broadcast_to(zi, (rows, 2)), dtype=np.float64, order="C")
    bb = np.ascontiguousarray(b, dtype=np.float64)
    aa = np.ascontiguousarray(a, dtype=np.float64)
    lib.biquad_rows(as_double_ptr(bb), as_double_ptr(aa), as_double_ptr(xc), as_double_ptr(y),
                    ctypes.c_long(rows), ctypes.c_long(n), as_double_ptr(z))
    return y, z


def _annex_start_state(b: np.ndarray, a: np.ndarray, tab: np.ndarray, mean10: np.ndarray):
    """State for a pass that starts the Annex's way on table ``tab`` (channels, samples).

    Annex A: ``x1 = Tab[0]; x0 = Tab[1]; Tab[0] = Tab[1] = y1`` (the 10-sample mean), then the
    loop from index 2 with ``x2 <- x1 <- x0``. So the first computed output, index 2, sees
    x[n-1] = Tab[1], x[n-2] = Tab[0] (the unfiltered values) and y[n-1] = y[n-2] = mean.
    """
    return _df2t_state(b, a, tab[:, 1], tab[:, 0], mean10, mean10)


# --------------------------------------------------------------------------------------------
# whole record
# --------------------------------------------------------------------------------------------
def _check_rate_warning(sample_rate_hz: float, cfc: int, stacklevel: int) -> None:
    """Warn below 10·F_H (Annex B.2.2.1) and when the response leaves the corridor."""
    f_h = CFC_CORRIDOR_HZ[cfc][0]
    if sample_rate_hz < 10.0 * f_h:
        warnings.warn(f"CFC {cfc}: sample rate {sample_rate_hz:g} Hz is below 10·F_H = "
                      f"{10.0 * f_h:g} Hz (ISO 6487:2002 B.2.2.1)", CFCWarning,
                      stacklevel=stacklevel + 1)
    bad = corridor_violations(sample_rate_hz, cfc)
    if bad:
        worst = bad[0]
        warnings.warn(f"CFC {cfc} at {sample_rate_hz:g} Hz: the filter response leaves the "
                      f"ISO 6487 Figure 1 corridor at {len(bad)} checked frequencies, e.g. "
                      f"{worst.gain_db:.2f} dB at {worst.freq_hz:.1f} Hz (limits "
                      f"{worst.lower_db:.2f}..{worst.upper_db:.2f} dB)", CFCWarning,
                      stacklevel=stacklevel + 1)


def _as_float_samples(samples: ArrayLike, what: str = "samples") -> np.ndarray:
    x = np.asarray(samples)
    if np.iscomplexobj(x):
        raise ValueError(f"{what} must be real, got complex values")
    x = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{what} contain non-finite values (NaN or inf)")
    return x


def _annex_filter_2d(x: np.ndarray, b: np.ndarray, a: np.ndarray, nadd: int) -> np.ndarray:
    """The Annex A algorithm on a C-contiguous (channels, N) float64 array, N >= 4.

    With ``core/native`` built, the steps below run in one compiled call
    (``annex_filter_rows`` in biquad.c: the same floats; this form is its reference).
    """
    c, n = x.shape
    lib = kernel("biquad")
    if lib is not None:
        y = np.empty((c, n))
        if lib.annex_filter_rows(as_double_ptr(b), as_double_ptr(a), as_double_ptr(x),
                                 as_double_ptr(y), ctypes.c_long(c), ctypes.c_long(n),
                                 ctypes.c_long(nadd)) != 0:
            raise MemoryError("CFC filter: out of memory")
        return y
    m = n + 2 * nadd  # IndexLastPoint + 1
    # FilterTab: anti-symmetric extension around the first and the last sample.
    tab = np.empty((c, m))
    tab[:, nadd:nadd + n] = x
    tab[:, :nadd] = 2.0 * x[:, :1] - x[:, nadd:0:-1]  # Tab[nadd-i-1] = 2·S[0] - S[i+1]
    # Tab[N+nadd+i] = 2·S[N-1] - S[N-i-2], i = 0 .. nadd-1 (nadd <= N-1 keeps indices >= 0)
    tab[:, nadd + n:] = 2.0 * x[:, -1:] - x[:, n - 1 - nadd:n - 1][:, ::-1]

    # Forward pass: outputs 0 and 1 are the mean of the first 10 table entries; lfilter runs
    # from index 2 with the state the Annex loop has there. fwd[:, j] is FilterTab[j + 2].
    mean_f = tab[:, :10].mean(axis=1)
    fwd, _ = second_order_filter(b, a, tab[:, 2:], _annex_start_state(b, a, tab, mean_f))

    # Backward pass over the forward result, reversed. Its start mean covers FilterTab[m-10:],
    # which for m < 12 (N = 4) reaches the two forward start values.
    short = max(0, 12 - m)
    mean_b = (fwd[:, max(0, m - 12):].sum(axis=1) + short * mean_f) / 10.0
    rev = fwd[:, ::-1]  # rev[:, j] is FilterTab[m - 1 - j]
    # Only FilterTab[nadd : nadd+N] is kept, so the backward loop is run from m-3 down to
    # nadd (rev indices 2 .. m-1-nadd); nadd >= 3 here, so the forward start values at
    # FilterTab[0..1] are never inputs of what is kept.
    bwd, _ = second_order_filter(b, a, rev[:, 2:m - nadd], _annex_start_state(b, a, rev, mean_b))
    return bwd[:, nadd - 2:][:, ::-1]


def cfc_filter(samples: ArrayLike, sample_rate_hz: float, cfc: int, axis: int = -1) -> np.ndarray:
    """Filter a record with the ISO 6487:2002 Annex A CFC filter (phaseless 4-pole Butterworth).

    Parameters
    ----------
    samples : array_like, real, finite
        One record (1-D) or several channels of equal length (N-D); filtered along ``axis``.
    sample_rate_hz : float
        Sample rate fs in Hz (the Annex's ``SampleRate`` is the interval T = 1/fs in s).
    cfc : int
        Channel frequency class: 60, 180, 600 or 1000.
    axis : int
        Time axis of ``samples``.

    Returns
    -------
    numpy.ndarray, float64, same shape as ``samples``.

    What is computed (Annex A, step by step, vectorised over channels)
    ------------------------------------------------------------------
    * F-3dB = 100 Hz (CFC 60) / 300 Hz (CFC 180); design frequency F-6dB = 1.25·F-3dB;
      coefficients as in ``cfc_coefficients``.
    * ``NumberOfAddPoints = min(max(int(0.01·fs), 100), N - 1)`` (``int`` round-safe, see
      ``_n_add_points``) samples are added at each end by anti-symmetric reflection,
      ``2·S[0] - S[i+1]`` and ``2·S[N-1] - S[N-i-2]``, so a straight line continues as itself.
    * Forward pass: its first two outputs are the mean of the first 10 extended samples, and
      the recursion from the third sample sees the first two *unfiltered* table values as its
      past inputs (the Annex's ``x1 = FilterTab[0]; x0 = FilterTab[1]``). Backward pass: the
      same with the mean of the last 10 forward outputs. ``scipy.signal.lfilter`` is started in
      exactly that state (DF-II-T state computed as ``lfiltic`` would), so the result agrees
      with a literal transcription of the Annex loops to rounding: max difference / max|x|
      <= 3e-13 measured from 600 Hz to 100 kHz, N = 4 .. 3000 (tested to 1e-12).
    * The extended ends are cut off again.

    Short records: N < 4 raises ``ValueError`` (the Annex's 10-sample start means need
    N + 2·min(100, N-1) >= 10 extended samples). For 4 <= N <= 11 the result is still
    exactly the Annex's, but the 10-sample start means then reach into the record itself (and
    for N = 4 the backward mean includes the forward start values): such a result says more
    about the start-value rule than about the signal. Any record shorter than a few filter time
    constants (~fs/F6 samples) is dominated by the end treatment.

    CFC 600 and 1000
    ----------------
    The Annex says its algorithm is unsuitable above CFC 180 (the response of a digital
    filter then depends on the sample rate); CFC 600/1000 are defined by the corridor of
    Figure 1. This function runs the *same* algorithm with F-3dB = 5/3·CFC (1000 Hz /
    1666.7 Hz, design 1250 Hz / 2083.3 Hz) and checks the digital response at the given sample
    rate against the corridor (``corridor_violations``); a ``CFCWarning`` says if it leaves it.
    At fs >= 10·F_H it stays inside (tested).

    Warnings and errors
    -------------------
    ``CFCWarning`` when fs < 10·F_H (ISO 6487 B.2.2.1; F_H = CFC for 60/180, 600/1000 Hz for
    CFC 600/1000) or when the response leaves the corridor. ``ValueError`` for an unknown
    class, fs not positive and finite, F-6dB >= fs/2, non-finite or complex samples, N < 4.

    How this differs from other CFC filters
    ---------------------------------------
    * ``scipy.signal.filtfilt(b, a, x)`` with these same coefficients differs only at the
      ends, but there by a lot on a record that does not start at zero: SciPy's defaults
      extend by ``padtype='odd'`` (also an anti-symmetric reflection) over only
      ``padlen = 3·max(len(a), len(b)) = 9`` samples instead of >= 100, and start each pass
      from ``lfilter_zi`` scaled by the first sample of the padded signal (the steady state of
      a constant) instead of the Annex's 10-sample means.
    * SAE J211-1 (and code derived from it) uses the design frequency 2.0775·CFC; ISO 6487
      Annex A uses 1.25·F-3dB = 25/12·CFC ≈ 2.0833·CFC (0.28 % higher). On crash pulses the
      outputs differ by <= 0.3 %; the start-value treatment matters more.
    * ``butter(4, ...)`` inside ``filtfilt`` would be 8 poles, not the CFC filter.
    """
    _check_rate_and_class(sample_rate_hz, cfc)
    x = _as_float_samples(samples)
    if x.ndim == 0:
        raise ValueError("samples must have at least one dimension")
    ax = axis + x.ndim if axis < 0 else axis
    if not 0 <= ax < x.ndim:
        raise ValueError(f"axis {axis} is out of range for samples with {x.ndim} dimensions")
    n = x.shape[ax]
    if n < MIN_SAMPLES:
        raise ValueError(f"CFC filter needs at least {MIN_SAMPLES} samples (ISO 6487 Annex A "
                         f"start values are 10-sample means), got {n}")
    fs = float(sample_rate_hz)
    _check_rate_warning(fs, cfc, stacklevel=2)
    b, a = cfc_coefficients(fs, cfc)
    nadd = _n_add_points(fs, n)

    last = ax == x.ndim - 1  # the common case: no axis moved there and back
    moved = x if last else np.moveaxis(x, ax, -1)
    lead_shape = moved.shape[:-1]
    x2 = np.ascontiguousarray(moved.reshape(-1, n))
    if x2.shape[0] == 0:
        return np.empty(x.shape)
    y2 = _annex_filter_2d(x2, b, a, nadd).reshape(*lead_shape, n)
    return y2 if last else np.moveaxis(y2, -1, ax)


class CFCFilter:
    """:func:`cfc_filter` of one class at one sample rate, designed and checked once.

    ``cfc_filter`` designs the filter and validates its input on every call, which is most
    of the cost on a short record; a fit that filters its simulated response thousands of
    times uses this instead. Calling it on a real 1-D record, or on (channels, N) records with
    time on the last axis, gives the very floats ``cfc_filter`` gives; a non-finite input is
    the same ``ValueError`` (found from the output: NaN and inf propagate through the
    recursion).
    """

    def __init__(self, sample_rate_hz: float, cfc: int) -> None:
        _check_rate_and_class(sample_rate_hz, cfc)
        self.sample_rate_hz = float(sample_rate_hz)
        self.cfc = int(cfc)
        _check_rate_warning(self.sample_rate_hz, self.cfc, stacklevel=2)
        self._b, self._a = cfc_coefficients(self.sample_rate_hz, self.cfc)
        self._nadd = _n_add_points(self.sample_rate_hz, None)

    def __call__(self, samples: np.ndarray) -> np.ndarray:
        x = np.ascontiguousarray(samples, dtype=np.float64)
        if x.ndim not in (1, 2):
            raise ValueError(f"CFCFilter: samples must be 1-D or 2-D, got {x.ndim} dimensions")
        n = x.shape[-1]
        if n < MIN_SAMPLES:
            raise ValueError(f"CFC filter needs at least {MIN_SAMPLES} samples (ISO 6487 "
                             f"Annex A start values are 10-sample means), got {n}")
        rows = x.reshape(-1, n)
        if rows.shape[0] == 0:
            return np.empty(x.shape)
        y = _annex_filter_2d(rows, self._b, self._a, min(self._nadd, n - 1)).reshape(x.shape)
        if not math.isfinite(float(y.sum())):
            if not np.all(np.isfinite(x)):
                raise ValueError("samples contain non-finite values (NaN or inf)")
        return y


# --------------------------------------------------------------------------------------------
# frequency response and the Figure 1 corridor
# --------------------------------------------------------------------------------------------
def cfc_frequency_response(freqs_hz: ArrayLike, sample_rate_hz: float, cfc: int) -> np.ndarray:
    """Two-pass (forward + backward) gain of the CFC filter, in dB, at ``freqs_hz``.

    The two passes multiply the 2-pole response H by its conjugate, so the record sees
    |H(e^{j·2·pi·f/fs})|², i.e. ``20·log10(|H|²)`` dB. For the Annex design this is
    -0.45 dB at the CFC, about -3 dB at F-3dB and -6.02 dB at the design frequency; it is
    -inf dB at Nyquist. Frequencies above fs/2 alias (the digital response is periodic).
    """
    b, a = cfc_coefficients(sample_rate_hz, cfc)
    f = np.asarray(freqs_hz, dtype=np.float64)
    # H = B(z^-1) / A(z^-1) at z = e^{j w}, as scipy.signal.freqz evaluates it at given
    # frequencies (its polynomial branch; the tests compare): numpy only, so that a node's
    # first filtered batch does not wait for scipy.signal to be imported
    zm1 = np.exp(-2j * np.pi * f.ravel() / float(sample_rate_hz))
    h = polyval(zm1, b) / polyval(zm1, a)
    with np.errstate(divide="ignore"):
        return (20.0 * np.log10(np.abs(h) ** 2)).reshape(f.shape)


def iso6487_corridor(freqs_hz: ArrayLike, cfc: int) -> tuple[np.ndarray, np.ndarray]:
    """Frequency-response limits of ISO 6487:2002 Figure 1, ``(lower_db, upper_db)``.

    The seed copy of the standard lost Figure 1's drawing and kept its legend (a ±0.5 dB;
    b +0.5/-1 dB; c +0.5/-4 dB; d +0.5 dB; e -24 dB/octave; f -∞; g -40 dB) and table (F_H,
    F_N = 1000, 1650 Hz for CFC 1000; 600, 1000 Hz for CFC 600). For CFC 60/180 the SAE J211-1
    values F_H = CFC, F_N = 100 / 300 Hz are used. The geometry chosen here, on a
    log-frequency axis (this is a reconstruction after SAE J211-1 Figure 1, not the drawing):

    Lower limit
        -0.5 dB for f < F_H (a; also below F_L <= 0.1 Hz: a digital low-pass must pass DC);
        from -1 dB at F_H (b) straight (in dB against log f) to -4 dB at F_N (c);
        -∞ above F_N (f).
    Upper limit
        +0.5 dB up to and including F_N (a, b, c, d);
        above F_N falling at 9 dB/octave for one octave (to -8.5 dB at 2·F_N; SAE J211-1's
        "d"), then at 24 dB/octave (e), and never below the -40 dB floor (g).

    At the discontinuities (F_H for the lower limit) the more lenient value is used.
    """
    if isinstance(cfc, bool) or cfc not in CFC_CORRIDOR_HZ:
        raise ValueError(f"unknown channel frequency class {cfc!r}")
    f_h, f_n = CFC_CORRIDOR_HZ[cfc]
    f = np.asarray(freqs_hz, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        lower = np.where(f < f_h, -0.5,
                         np.where(f <= f_n,
                                  -1.0 - 3.0 * np.log(f / f_h) / np.log(f_n / f_h), -np.inf))
        octaves = np.log2(f / f_n)
        falling = np.where(octaves <= 1.0, 0.5 - 9.0 * octaves, 0.5 - 9.0 - 24.0 * (octaves - 1))
        upper = np.where(f <= f_n, 0.5, np.maximum(falling, _FLOOR_DB))
    return lower, upper


class CorridorViolation(NamedTuple):
    """One checked frequency where the filter's two-pass gain is outside the corridor."""

    freq_hz: float
    gain_db: float
    lower_db: float
    upper_db: float


def _corridor_grid(sample_rate_hz: float, cfc: int) -> np.ndarray:
    f_h, f_n = CFC_CORRIDOR_HZ[cfc]
    nyq = 0.5 * sample_rate_hz
    # Dense log grid from F_L to just below Nyquist, plus the corners and their close sides,
    # where a response is most likely to touch a limit.
    grid = np.geomspace(_F_L_HZ, nyq * (1.0 - 1e-9), 4000)
    corners = np.array([f_h, f_n, 2.0 * f_n]) * np.array([[1.0 - 1e-9], [1.0], [1.0 + 1e-9]])
    grid = np.concatenate([grid, corners.ravel()])
    return np.unique(grid[(grid > 0.0) & (grid < nyq)])


@lru_cache(maxsize=64)
def _corridor_violations_cached(sample_rate_hz: float, cfc: int) -> tuple[CorridorViolation, ...]:
    f = _corridor_grid(sample_rate_hz, cfc)
    gain = cfc_frequency_response(f, sample_rate_hz, cfc)
    lower, upper = iso6487_corridor(f, cfc)
    # 1e-9 dB slack: the limits are drawn lines, not numbers to the last bit.
    bad = (gain < lower - 1e-9) | (gain > upper + 1e-9)
    margin = np.maximum(lower - gain, gain - upper)
    order = np.argsort(-margin[bad], kind="stable")
    idx = np.flatnonzero(bad)[order]
    return tuple(CorridorViolation(float(f[i]), float(gain[i]), float(lower[i]), float(upper[i]))
                 for i in idx)


def corridor_violations(sample_rate_hz: float, cfc: int) -> list[CorridorViolation]:
    """Frequencies where the CFC filter at ``sample_rate_hz`` leaves the Figure 1 corridor.

    The two-pass gain (``cfc_frequency_response``) is checked against ``iso6487_corridor`` on
    a log grid of 4000 frequencies from 0.1 Hz to just below Nyquist plus F_H, F_N, 2·F_N and
    their immediate neighbours. Above Nyquist a digital filter has no response of its own
    (that is the anti-aliasing filter's job), so nothing there is checked. Returns the
    violations worst first (largest excess over a limit); an empty list means inside.
    """
    _check_rate_and_class(sample_rate_hz, cfc)
    return list(_corridor_violations_cached(float(sample_rate_hz), int(cfc)))


# The streaming form lives in its own module; importable from here as before.
from crash_pipeline.core.cfc_streaming import StreamingCFC  # noqa: E402
