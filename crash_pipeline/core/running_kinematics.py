"""Velocity and dynamic crush from contact, a block of samples at a time, without a Python loop.

The block form of :class:`crash_pipeline.core.streaming.RunningKinematics`, whose per-sample
loop stays the reference: the same trapezoidal recursion with the same floating-point
operations in the same order, so the results are the same floats (the tests hold them to the
bit, for any split of a record into blocks). The recursion ``v[i] = v[i-1] + dt·(a[i-1] + a[i])/2``
is a running sum, and ``np.cumsum`` adds strictly left to right, as the loop does.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RunningKinematics"]


def _running_sum(start: float, increments: np.ndarray) -> np.ndarray:
    """``start + inc[0]``, ``(start + inc[0]) + inc[1]``, ...: the loop's ``s += inc``."""
    return np.cumsum(np.concatenate(([start], increments)))[1:]


class RunningKinematics:
    """Velocity and dynamic crush from contact, block by block (trapezoidal rule).

    The conventions of :func:`crash_pipeline.core.kinematics.integrate_kinematics`: before
    contact v = v0 and crush = 0; a contact between samples integrates the partial first
    interval with the linearly interpolated acceleration. Times must increase, within a block
    and from one block to the next.
    """

    def __init__(self, impact_speed_mps: float, contact_time_s: float) -> None:
        self.v0 = float(impact_speed_mps)
        self.tc = float(contact_time_s)
        self._t: float | None = None  # last sample seen
        self._a: float | None = None
        self._v = self.v0
        self._x = 0.0

    def push(self, t_s: np.ndarray, accel_mps2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Velocity [m/s] and crush [m] at the samples ``t_s`` [s] of acceleration [m/s²]."""
        t = np.asarray(t_s, dtype=np.float64).reshape(-1)
        a = np.asarray(accel_mps2, dtype=np.float64).reshape(-1)
        n = t.size
        if a.size != n:
            raise ValueError(f"RunningKinematics.push: {n} times but {a.size} accelerations")
        vel = np.full(n, self.v0)
        crush = np.zeros(n)
        if n == 0:
            return vel, crush
        if np.any(np.diff(t) <= 0.0) or (self._t is not None and t[0] <= self._t):
            raise ValueError("RunningKinematics.push: times must increase")
        i = int(np.searchsorted(t, self.tc, side="left"))  # first sample at/after contact
        if i < n:
            if self._t is None or self._t < self.tc:
                self._contact_sample(t, a, i)
                vel[i], crush[i] = self._v, self._x
                i += 1
            if i < n:
                self._advance(t[i:], a[i:], vel[i:], crush[i:])
        self._t, self._a = float(t[-1]), float(a[-1])
        return vel, crush

    def _contact_sample(self, t: np.ndarray, a: np.ndarray, i: int) -> None:
        """The first sample at/after contact: the partial interval from the contact instant."""
        ti, ai = float(t[i]), float(a[i])
        t_prev, a_prev = (self._t, self._a) if i == 0 else (float(t[i - 1]), float(a[i - 1]))
        if t_prev is None or ti == self.tc:
            a0 = ai
        else:
            a0 = a_prev + (ai - a_prev) * (self.tc - t_prev) / (ti - t_prev)
        dt = ti - self.tc
        v_new = self.v0 + dt * (a0 + ai) / 2.0
        self._x = dt * (self.v0 + v_new) / 2.0
        self._v = v_new
        self._t, self._a = ti, ai

    def _advance(self, t: np.ndarray, a: np.ndarray, vel: np.ndarray, crush: np.ndarray) -> None:
        """Samples after the contact sample, continuing from the state: into ``vel``, ``crush``."""
        tt = np.concatenate(([self._t], t))
        aa = np.concatenate(([self._a], a))
        dt = tt[1:] - tt[:-1]
        vel[:] = _running_sum(self._v, dt * (aa[:-1] + aa[1:]) / 2.0)
        vv = np.concatenate(([self._v], vel))
        crush[:] = _running_sum(self._x, dt * (vv[:-1] + vv[1:]) / 2.0)
        self._v, self._x = float(vel[-1]), float(crush[-1])
