"""Block-wise forms of the core for the node pipeline (no ROS here).

Each class takes consecutive blocks of one record and gives the same numbers as the
whole-record functions (to rounding, or within the documented streaming-filter bound), so the
nodes and the offline ``analyze`` agree.
"""

from __future__ import annotations

import numpy as np

#: The node pipeline's streaming-filter tolerance: the backward-pass start error decays below
#: this, so the stream equals the whole-record filter to ~1e-14 of the peak (see StreamingCFC).
PIPELINE_DECAY_TOLERANCE = 1e-15


class CFCBank:
    """Several channels through several CFC classes, released on one common time base.

    The classes have different look-aheads (CFC 60 needs longer than CFC 180), so each block's
    output holds only the samples that every class has finished: ``push`` returns
    ``{cfc: (n_channels, n)}`` with the same n for all classes.
    """

    def __init__(self, sample_rate_hz: float, classes: tuple[int, ...], n_channels: int,
                 decay_tolerance: float = PIPELINE_DECAY_TOLERANCE,
                 block_samples: int | None = None) -> None:
        """``block_samples``: the size of the blocks to come, if known. A filter releases its
        output in steps of its hop (default its window L: two backward passes per sample);
        blocks smaller than L get a hop of one block, so that every block releases output,
        with a shorter look-ahead, for more backward passes (at 100-sample blocks, CFC 60 at
        10 kHz: ~8 per sample, a look-ahead of 786 samples instead of 1373)."""
        from crash_pipeline.core.cfc import StreamingCFC
        from crash_pipeline.core.cfc_streaming import window_samples

        self.classes = tuple(int(c) for c in classes)
        self.n_channels = int(n_channels)
        self._filters = {}
        for c in self.classes:
            small = block_samples is not None and 1 <= int(block_samples) < window_samples(
                sample_rate_hz, c, decay_tolerance)
            self._filters[c] = StreamingCFC(
                sample_rate_hz, c, decay_tolerance=decay_tolerance,
                hop_samples=int(block_samples) if small else None)  # type: ignore[arg-type]
        self._pending = {c: np.empty((self.n_channels, 0)) for c in self.classes}

    @property
    def latency_samples(self) -> int:
        return max(f.latency_samples for f in self._filters.values())

    def _release(self) -> dict[int, np.ndarray]:
        n = min(p.shape[1] for p in self._pending.values())
        out = {c: p[:, :n] for c, p in self._pending.items()}
        self._pending = {c: p[:, n:] for c, p in self._pending.items()}
        return out

    def push(self, block: np.ndarray) -> dict[int, np.ndarray]:
        """``block``: (n_channels, n) samples; returns the finished part of every class."""
        for c, f in self._filters.items():
            got = f.push(block)
            self._pending[c] = np.concatenate([self._pending[c], got.reshape(self.n_channels, -1)],
                                              axis=1)
        return self._release()

    def flush(self) -> dict[int, np.ndarray]:
        for c, f in self._filters.items():
            got = f.flush()
            self._pending[c] = np.concatenate([self._pending[c], got.reshape(self.n_channels, -1)],
                                              axis=1)
        return self._release()


class RunningKinematics:
    """Velocity and dynamic crush from contact, sample by sample (trapezoidal rule).

    The same conventions as :func:`crash_pipeline.core.kinematics.integrate_kinematics`:
    before contact v = v0 and crush = 0; a contact between samples integrates the partial first
    interval with the linearly interpolated acceleration.
    """

    def __init__(self, impact_speed_mps: float, contact_time_s: float) -> None:
        self.v0 = float(impact_speed_mps)
        self.tc = float(contact_time_s)
        self._t = self._a = None  # last sample seen
        self._v = self.v0
        self._x = 0.0

    def push(self, t_s: np.ndarray, accel_mps2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = t_s.size
        vel = np.empty(n)
        crush = np.empty(n)
        for i in range(n):
            t, a = float(t_s[i]), float(accel_mps2[i])
            if t < self.tc:
                vel[i], crush[i] = self.v0, 0.0
            else:
                if self._t is None or self._t < self.tc:
                    # first sample at/after contact: partial interval from tc
                    if self._t is None or t == self.tc:
                        a0 = a
                    else:
                        a0 = self._a + (a - self._a) * (self.tc - self._t) / (t - self._t)
                    dt = t - self.tc
                    v_new = self.v0 + dt * (a0 + a) / 2.0
                    self._x = dt * (self.v0 + v_new) / 2.0
                    self._v = v_new
                else:
                    dt = t - self._t
                    v_new = self._v + dt * (self._a + a) / 2.0
                    self._x += dt * (self._v + v_new) / 2.0
                    self._v = v_new
                vel[i], crush[i] = self._v, self._x
            self._t, self._a = t, a
        return vel, crush
