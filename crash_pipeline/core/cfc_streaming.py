"""The ISO 6487 Annex A CFC filter fed block by block, for the pipeline's nodes.

The same filter as :func:`crash_pipeline.core.cfc.cfc_filter` (same coefficients, same
anti-symmetric extension and start values), with a bounded look-ahead: each block's output is
released once the backward pass it depends on has decayed below the tolerance.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numpy.typing import ArrayLike

from crash_pipeline.core.cfc import (
    CFCWarning,
    _annex_start_state,
    _as_float_samples,
    _check_rate_and_class,
    _check_rate_warning,
    _df2t_state,
    _n_add_points,
    cfc_coefficients,
    cfc_filter,
    second_order_filter,
)

__all__ = ["StreamingCFC"]


def window_samples(sample_rate_hz: float, cfc: int,
                   decay_tolerance: float | None = None) -> int:
    """L of ``StreamingCFC(sample_rate_hz, cfc, decay_tolerance=...)`` without building one:
    the backward pass's run-in, from the class's coefficients alone (None: its default)."""
    _check_rate_and_class(sample_rate_hz, cfc)
    tol = StreamingCFC._RAMP_TOL if decay_tolerance is None else float(decay_tolerance)
    return _decay_length(cfc_coefficients(float(sample_rate_hz), int(cfc))[1], tol)


def _decay_length(a: np.ndarray, tol: float) -> int:
    """Smallest L with ||A^n||_2 <= tol for all n >= L, A the DF-II-T zero-input matrix.

    A is diagonalisable (distinct poles), so ||A^n|| <= cond(V)·r^n with V its eigenvectors
    and r the pole radius; L = ceil(log(tol/cond(V)) / log(r)).
    """
    mat = np.array([[-a[1], 1.0], [-a[2], 0.0]])
    eigval, eigvec = np.linalg.eig(mat)
    r = float(np.max(np.abs(eigval)))
    kappa = float(np.linalg.cond(eigvec))
    return max(1, math.ceil(math.log(tol / kappa) / math.log(r)))


class StreamingCFC:
    """The ISO 6487 Annex A CFC filter fed in blocks, with a bounded look-ahead.

    ``push(block)`` returns the output samples that are final so far, ``flush()`` the rest;
    concatenated, they have the input's length and match ``cfc_filter`` on the whole record.
    Blocks are 1-D, or 2-D ``(channels, samples)`` with time on the last axis (as
    ``cfc_filter``'s default); block sizes are arbitrary (including 0 and 1).

    How
    ---
    * Forward pass: exact. The first ``NumberOfAddPoints + 1`` samples (``int(0.01·fs)``,
      at least 100, +1) are held back until the left anti-symmetric extension can be built,
      then the forward recursion runs causally, state carried from block to block, giving
      bit-for-bit the whole-record forward pass.
    * Backward pass: for output sample j the whole-record backward pass depends on the whole
      future. Here it runs over a window of at least ``window_samples`` (L) forward outputs
      past j, started from a ramp steady state fitted to the window's last two forward values
      (the backward filter's exact state if the signal were a straight line there). The start
      error then decays as the filter's zero-input response: L is the smallest n with
      ||A^n||_2 <= 2e-7 for the DF-II-T matrix A (via cond(V)·r^n), so that even a start
      error of 5 peak values decays below 1e-6 of the peak. Windows are run every
      ``hop_samples`` H (default L), costing ~(L + H)/H = 2 backward passes per sample.
    * ``flush()`` builds the right extension from the last samples kept and ends both passes
      exactly as the Annex does, so the last < L + H samples are exact.

    Bound and measurement
    ---------------------
    Documented bound: ``max|stream - cfc_filter| <= 1e-6·max|x|``. Measured at 10 kHz
    (N = 33 008; white noise, random steps every 50 samples, a crash-like pulse starting at
    -14, a ramp; block sizes 1, 7, 100, 10 000), as max difference / max|x|:
    CFC 60 (L = 343, H = 343, latency 685 samples = 68.5 ms): <= 2.4e-9 (steps; pulse 1e-10,
    ramp 2e-14); CFC 180 (L = 108, latency 215 samples = 21.5 ms): <= 7e-9 (steps; pulse
    3e-10, ramp 2e-15). At 5, 20 and 50 kHz, all classes: <= 2.2e-8.
    Records shorter than ``NumberOfAddPoints + 1`` are filtered whole at ``flush()`` (exact,
    with the Annex's N - 1 cap on the extension).

    State is O(L + NumberOfAddPoints) per channel between calls; nothing grows with the record.
    ``flush()`` resets the object for a new record. ``decay_tolerance`` (default 2e-7) sets L;
    at 1e-15 (the node pipeline's choice) L = 687 / 223 at CFC 60 / 180, 10 kHz (latency 137 /
    45 ms), and the stream matched the whole
    record to 3e-15 / 4e-16 of the peak on the pole sample.
    """

    _RAMP_TOL = 2e-7

    def __init__(self, sample_rate_hz: float, cfc: int, *, hop_samples: int | None = None,
                 decay_tolerance: float = _RAMP_TOL) -> None:
        _check_rate_and_class(sample_rate_hz, cfc)
        self._fs = float(sample_rate_hz)
        self._cfc = int(cfc)
        _check_rate_warning(self._fs, self._cfc, stacklevel=2)
        self._b, self._a = cfc_coefficients(self._fs, self._cfc)
        self._nadd = _n_add_points(self._fs, None)
        if not 0.0 < decay_tolerance < 1.0:
            raise ValueError(f"decay_tolerance must lie in (0, 1), got {decay_tolerance!r}")
        # A smaller tolerance buys a closer match with the whole-record filter for a longer
        # look-ahead: the node pipeline uses 1e-15 so that its results equal `analyze`'s.
        self._window = _decay_length(self._a, float(decay_tolerance))
        if hop_samples is None:
            hop_samples = self._window
        if int(hop_samples) < 1:
            raise ValueError(f"hop_samples must be >= 1, got {hop_samples!r}")
        self._hop = int(hop_samples)
        # DC group delay of b/a (samples), for the ramp steady state of the backward start:
        # sum(n·b)/sum(b) - sum(n·a)/sum(a), and sum(n·b)/sum(b) = 1 for b ∝ [1, 2, 1].
        a = self._a
        self._tau = 1.0 - (a[1] + 2.0 * a[2]) / (a[0] + a[1] + a[2])
        self._reset()

    # -- properties -----------------------------------------------------------------------
    @property
    def sample_rate_hz(self) -> float:
        """Sample rate in Hz."""
        return self._fs

    @property
    def cfc(self) -> int:
        """Channel frequency class."""
        return self._cfc

    @property
    def window_samples(self) -> int:
        """L: the least number of forward outputs the backward pass runs in past each output."""
        return self._window

    @property
    def hop_samples(self) -> int:
        """H: outputs are released in steps of at least H samples (except at ``flush``)."""
        return self._hop

    @property
    def latency_samples(self) -> int:
        """Look-ahead: output sample j is returned by the ``push`` that delivers input j + this.

        Equal to ``max(L + H, NumberOfAddPoints + 1) - 1``; after n pushed samples at least
        ``n - latency_samples`` output samples have been returned.
        """
        return max(self._window + self._hop, self._nadd + 1) - 1

    @property
    def pending_samples(self) -> int:
        """Input samples pushed but not yet returned (<= ``latency_samples`` after a push)."""
        return self._n_in - self._n_out

    # -- API --------------------------------------------------------------------------------
    def push(self, block: ArrayLike) -> np.ndarray:
        """Feed the next samples; return the output samples that became final (maybe none)."""
        x = self._as_block(block)
        if x.shape[1] == 0:
            return self._shape_out(np.empty((self._nch, 0)))
        self._n_in += x.shape[1]
        if self._fwd is None:
            self._head.append(x)
            if self._n_in < self._nadd + 1:
                return self._shape_out(np.empty((self._nch, 0)))
            x = np.concatenate(self._head, axis=1)
            self._head = []
            self._start_forward(x)
        else:
            y, self._zf = second_order_filter(self._b, self._a, x, self._zf)
            self._fwd = np.concatenate([self._fwd, y], axis=1)
            self._tail = np.concatenate([self._tail, x], axis=1)[:, -(self._nadd + 1):]
        return self._shape_out(self._release())

    def flush(self) -> np.ndarray:
        """End of record: return all remaining output samples and reset for a new record.

        Raises ``ValueError`` if the whole record has fewer than 4 samples (as ``cfc_filter``).
        """
        try:
            if self._fwd is None:
                if self._n_in == 0:
                    return self._shape_out(np.empty((self._nch or 1, 0)))
                x = np.concatenate(self._head, axis=1)
                with warnings.catch_warnings():
                    # The constructor already warned about the rate.
                    warnings.simplefilter("ignore", CFCWarning)
                    return self._shape_out(cfc_filter(x, self._fs, self._cfc, axis=-1))
            b, a, nadd = self._b, self._a, self._nadd
            tail = self._tail  # x[N-1-nadd .. N-1]
            ext = 2.0 * tail[:, nadd:nadd + 1] - tail[:, nadd - 1::-1]  # 2·S[N-1] - S[N-i-2]
            y_ext, _ = second_order_filter(b, a, ext, self._zf)
            g = np.concatenate([self._fwd, y_ext], axis=1)
            mean_b = g[:, -10:].mean(axis=1)
            rev = g[:, ::-1]
            out, _ = second_order_filter(b, a, rev[:, 2:], _annex_start_state(b, a, rev, mean_b))
            n_fwd = self._fwd.shape[1]
            return self._shape_out(out[:, g.shape[1] - n_fwd - 2:][:, ::-1])
        finally:
            self._reset()

    # -- internals ----------------------------------------------------------------------------
    def _reset(self) -> None:
        self._nch: int | None = None
        self._one_d: bool | None = None
        self._n_in = 0
        self._n_out = 0
        self._head: list[np.ndarray] = []
        self._fwd: np.ndarray | None = None  # forward outputs of samples not yet released
        self._tail: np.ndarray | None = None  # last nadd + 1 input samples
        self._zf: np.ndarray | None = None  # forward lfilter state

    def _as_block(self, block: ArrayLike) -> np.ndarray:
        x = _as_float_samples(block, "block")
        if x.ndim not in (1, 2):
            raise ValueError(f"block must be 1-D or 2-D (channels, samples), got {x.ndim}-D")
        one_d = x.ndim == 1
        x2 = x.reshape(1, -1) if one_d else x
        if self._nch is None:
            self._nch, self._one_d = x2.shape[0], one_d
        elif x2.shape[0] != self._nch or one_d != self._one_d:
            raise ValueError(f"block shape {x.shape} does not match the first block's channels")
        return x2

    def _shape_out(self, y: np.ndarray) -> np.ndarray:
        self._n_out += y.shape[1]
        return y[0].copy() if self._one_d in (None, True) else np.ascontiguousarray(y)

    def _start_forward(self, x: np.ndarray) -> None:
        """Left extension + forward pass started as in the Annex, once nadd + 1 samples are in."""
        b, a, nadd = self._b, self._a, self._nadd
        left = 2.0 * x[:, :1] - x[:, nadd:0:-1]  # Tab[nadd-i-1] = 2·S[0] - S[i+1]
        tab = np.concatenate([left, x], axis=1)
        mean_f = tab[:, :10].mean(axis=1)
        y, self._zf = second_order_filter(b, a, tab[:, 2:], _annex_start_state(b, a, tab, mean_f))
        self._fwd = y[:, nadd - 2:]  # forward outputs of the record samples
        self._tail = x[:, -(nadd + 1):]

    def _release(self) -> np.ndarray:
        """Backward pass over the pending window; release all but the last L samples."""
        fwd = self._fwd
        w = fwd.shape[1]
        if w < self._window + self._hop:
            return np.empty((self._nch, 0))
        b, a = self._b, self._a
        rev = fwd[:, ::-1]
        r0, r1 = rev[:, 0], rev[:, 1]
        s = r1 - r0  # slope per sample, in backward time
        x1, x2 = r0 - s, r0 - 2.0 * s  # the straight line continued before the window start
        zi = _df2t_state(b, a, x1, x2, x1 - s * self._tau, x2 - s * self._tau)
        out, _ = second_order_filter(b, a, rev, zi)
        keep = w - self._window
        self._fwd = fwd[:, keep:].copy()
        return out[:, self._window:][:, ::-1]
