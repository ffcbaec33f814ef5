"""One-sided amplitude spectra of crash channels (seed report ch. 4.2.4 and 4.3.2, FFT).

Normalisation (amplitude spectrum, not a power density): for a record of N samples, window
``w`` (periodic/DFT-even form from ``scipy.signal.get_window``) and DFT ``X_k``,

    A_k = 2·|X_k| / Σw   (0 < k < N/2),    A_0 = |X_0| / Σw,    A_{N/2} = |X_{N/2}| / Σw.

Σw = N·CG is the window's coherent gain, so a sine ``A·sin(2πft)`` whose frequency falls on a
bin gives a peak of exactly ``A`` with any window (rectangular: Σw = N). Off-bin sines read low
by the window's scalloping loss (rectangular up to 36 %, Hann up to 15 %, ``flattop`` < 0.1 %);
use ``window="flattop"`` to read amplitudes, a Hann window to resolve frequencies. Zero padding
(``nfft > N``) interpolates the spectrum and keeps the same normalisation. A constant ``c``
(detrend off) reads ``c`` at 0 Hz.

The crash event is a transient, so its spectrum depends on the analysis window: pass
``t_start_s``/``t_end_s`` (seconds after the first sample) to analyse the event (e.g. contact
to contact + 200 ms) rather than a 3 s record that is mostly rest.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["amplitude_spectrum"]


def amplitude_spectrum(
    samples: ArrayLike,
    sample_rate_hz: float,
    *,
    window: str | tuple[str, float] | None = "hann",
    detrend: Literal["constant", "linear"] | None = "constant",
    t_start_s: float | None = None,
    t_end_s: float | None = None,
    nfft: int | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """One-sided amplitude spectrum ``(freqs_hz, amplitude)``; amplitude in the samples' unit.

    Parameters
    ----------
    samples : 1-D signal.
    sample_rate_hz : sampling rate, Hz.
    window : ``scipy.signal.get_window`` name (``"hann"``, ``"flattop"``, ``("tukey", 0.1)``,
        ...); ``None`` or ``"boxcar"`` for rectangular. Normalised by its coherent gain (module
        docstring).
    detrend : ``"constant"`` (remove the mean, default), ``"linear"``, or ``None``; applied to
        the analysed segment before windowing.
    t_start_s, t_end_s : analysed segment, seconds after the first sample (inclusive start,
        exclusive end; sample indices ``round(t·fs)``). Default: the whole record.
    nfft : FFT length >= segment length (zero padding); default the segment length.
    """
    x = np.asarray(samples, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"samples: expected a 1-D array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("samples: contains non-finite values")
    fs = float(sample_rate_hz)
    if not (math.isfinite(fs) and fs > 0.0):
        raise ValueError(f"sample_rate_hz must be finite and > 0, got {sample_rate_hz!r}")
    i0 = 0 if t_start_s is None else int(round(float(t_start_s) * fs))
    i1 = x.size if t_end_s is None else int(round(float(t_end_s) * fs))
    i0, i1 = max(0, i0), min(x.size, i1)
    seg = x[i0:i1]
    n = seg.size
    if n < 2:
        raise ValueError(f"analysed segment has {n} samples; need at least 2")
    if detrend is not None:
        from scipy.signal import detrend as _detrend

        seg = _detrend(seg, type=detrend)
    if window is None:
        w = np.ones(n)
    else:
        # imported where used: scipy.signal costs a process ~0.4 s (it imports scipy.stats),
        # and the diagnosis node imports the plots module that imports this one
        from scipy.signal import get_window

        w = get_window(window, n, fftbins=True)
    n_fft = n if nfft is None else int(nfft)
    if n_fft < n:
        raise ValueError(f"nfft={n_fft} shorter than the segment ({n} samples)")
    spec = np.abs(np.fft.rfft(seg * w, n=n_fft)) / float(np.sum(w))
    # One-sided: fold the negative frequencies onto the positive ones, except DC and the
    # Nyquist bin (present only for even n_fft), which have no mirror image.
    spec[1:] *= 2.0
    if n_fft % 2 == 0:
        spec[-1] /= 2.0
    freqs = np.fft.rfftfreq(n_fft, d=1.0 / fs)
    return freqs, spec
