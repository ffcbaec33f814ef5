"""A 2-pole Butterworth section and its zero-phase (forward-backward) application.

The diagnosis' noise band (a 30 Hz high-pass) and the ASI's 13 Hz low-pass (EN 1317-1) need
``scipy.signal.butter(2, fc, btype, fs=fs, output="sos")`` and ``scipy.signal.sosfiltfilt``
on one section, nothing more; importing ``scipy.signal`` costs a process ~0.4 s (it pulls in
``scipy.stats``), on the start-up path of every diagnosis node. This module is those two
calls for one second-order section: the bilinear-transform design (the same construction as
ISO 6487 Annex A's CFC coefficients, ``core.cfc.cfc_coefficients``) and SciPy's
forward-backward scheme (odd extension, steady-state initial conditions), run on the same
compiled recursion as the CFC filter. ``test/core/test_butterworth.py`` checks both against
SciPy.
"""

from __future__ import annotations

import math

import numpy as np

from crash_pipeline.core.cfc import annex_a_section, second_order_filter


def butter2(cutoff_hz: float, sample_rate_hz: float, btype: str = "low"
            ) -> tuple[np.ndarray, np.ndarray]:
    """``(b, a)`` of ``scipy.signal.butter(2, cutoff_hz, btype, fs=sample_rate_hz)``
    (``btype`` ``"low"`` or ``"high"``), from the pre-warped analogue prototype
    ``1 / (s² + √2 s + 1)`` at ``Wa = tan(pi fc / fs)``."""
    if not 0.0 < cutoff_hz < 0.5 * sample_rate_hz:
        raise ValueError(f"cut-off {cutoff_hz:g} Hz must lie in (0, {0.5 * sample_rate_hz:g})"
                         " Hz (below Nyquist)")
    if btype not in ("low", "high"):
        raise ValueError(f"btype must be 'low' or 'high', got {btype!r}")
    # the low-pass is ISO 6487 Annex A's section with the cut-off as its F6 (one pass is
    # -3 dB there, the Annex's forward-backward -6 dB); the high-pass has the same poles and
    # the prototype's zeros at s = 0 (b ∝ [1, -2, 1], unit gain at Nyquist)
    b, a = annex_a_section(cutoff_hz, sample_rate_hz)
    if btype == "low":
        return b, a
    wa = math.tan(math.pi * cutoff_hz / sample_rate_hz)
    b0 = 1.0 / (1.0 + math.sqrt(2.0) * wa + wa * wa)
    return np.array([b0, -2.0 * b0, b0]), a


def steady_state(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``scipy.signal.lfilter_zi(b, a)`` for one section (``a[0] = 1``): the filter state
    that a unit step leaves, solved in closed form."""
    r0 = b[1] - a[1] * b[0]
    r1 = b[2] - a[2] * b[0]
    z0 = (r0 + r1) / (1.0 + a[1] + a[2])
    return np.array([z0, r1 - a[2] * z0])


def filtfilt(b: np.ndarray, a: np.ndarray, x: np.ndarray, padlen: int | None = None
             ) -> np.ndarray:
    """``scipy.signal.sosfiltfilt`` of one section on a 1-D record: forward, then backward,
    each pass started in the steady state of its first input. ``padlen``: samples of odd
    extension at each end (None: SciPy's default for one section, 9; 0: none, as
    ``padtype=None``)."""
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"filtfilt expects a 1-D record, got shape {x.shape}")
    edge = 9 if padlen is None else int(padlen)
    if edge:
        if x.size <= edge:
            raise ValueError(f"the record ({x.size} samples) must be longer than the padding "
                             f"({edge})")
        ext = np.concatenate((2.0 * x[0] - x[edge:0:-1], x, 2.0 * x[-1] - x[-2:-edge - 2:-1]))
    else:
        ext = x
    zi = steady_state(b, a)
    fwd, _ = second_order_filter(b, a, ext[None, :], (zi * ext[0])[None, :])
    rev = fwd[0, ::-1]
    bwd, _ = second_order_filter(b, a, rev[None, :], (zi * rev[0])[None, :])
    y = bwd[0, ::-1]
    return y[edge:y.size - edge] if edge else y
