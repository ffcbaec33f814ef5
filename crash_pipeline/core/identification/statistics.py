"""Noise statistics of the fits: HAC (Newey-West type) covariance, t quantile, 95 % CIs.

Filtered crash data are strongly autocorrelated (a CFC 180 channel at 10 kHz has ~30
correlated samples), so white-residual covariances are far too narrow; the sandwich here uses
the residuals' Toeplitz autocovariance with a Bartlett taper instead.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.special import stdtrit


def _t_quantile(dof: int) -> float:
    # Student's t quantile: what scipy.stats.t.ppf computes (it calls stdtrit), without the
    # ~0.8 s that importing scipy.stats adds to every process that fits a model
    return float(stdtrit(max(int(dof), 1), 0.975))


def _correlate_full(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``scipy.signal.correlate(x, y, mode="full", method="fft")`` for real 1-D arrays (to
    rounding): z[k] = sum_i x[i] y[i - k + len(y) - 1]. By numpy's FFT: scipy.signal imports
    scipy.stats, ~1.2 s of start-up for every process that fits a model."""
    m = x.size + y.size - 1
    nfft = 1 << max(0, (m - 1).bit_length())
    return np.fft.irfft(np.fft.rfft(x, nfft) * np.fft.rfft(y[::-1], nfft), nfft)[:m]


def _toeplitz_sandwich(G: np.ndarray, r: np.ndarray, max_lag: int) -> np.ndarray:
    """G^T S G with S_ij = w(|i-j|) gamma(|i-j|): the residual autocovariance, Bartlett taper."""
    n, p = G.shape
    L = int(min(max_lag, n - 1))
    rc = r - r.mean()
    gam = _correlate_full(rc, rc)[n - 1:n + L] / n
    w = 1.0 - np.arange(L + 1) / (L + 1.0)
    out = np.zeros((p, p))
    for a in range(p):
        for b in range(a, p):
            cab = _correlate_full(G[:, b], G[:, a])  # sum_i Ga_i Gb_{i+l}
            mid = n - 1
            pos = cab[mid:mid + L + 1]
            neg = cab[mid - L:mid + 1][::-1]
            val = float(np.sum(w * gam * pos) + np.sum(w[1:] * gam[1:] * neg[1:]))
            out[a, b] = out[b, a] = val
    return out


def _ci(theta: np.ndarray, cov: np.ndarray, names: Sequence[str], dof: int
        ) -> tuple[dict[str, tuple[float, float]], dict[str, float]]:
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    q = _t_quantile(dof)
    ci = {nm: (float(theta[i] - q * se[i]), float(theta[i] + q * se[i]))
          for i, nm in enumerate(names)}
    return ci, {nm: float(se[i]) for i, nm in enumerate(names)}


def _hac_dof(n: int, lag: int, p: int = 2) -> int:
    """Degrees of freedom for the t quantile of a HAC-based CI: about n / L independent blocks.

    A Bartlett estimate over L lags carries roughly n / L degrees of freedom (fixed-b
    reasoning), and the fit itself removes residual power where the regressors live, so the
    estimate runs low; the wider quantile compensates (checked by coverage tests).
    """
    return max(int(n // max(lag, 1)) - p, 1)


def _determined(ci: Mapping[str, tuple[float, float]], params: Mapping[str, float]
                ) -> dict[str, bool]:
    """A parameter counts as identified when its 95 % CI is finite and narrower than +-|value|."""
    out = {}
    for nm, (lo, hi) in ci.items():
        val = float(params[nm])
        out[nm] = bool(math.isfinite(lo) and math.isfinite(hi) and 0.5 * (hi - lo) <= abs(val))
    return out


def _lag(t: np.ndarray, lag_s: float) -> int:
    return max(1, round(lag_s / float(np.median(np.diff(t)))))
