"""Numerical pieces of the extended 1D model: the contact solution, interpolation between
RK4 nodes, exact free motion after separation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class ContactSolution:
    """Body state on the output samples from contact on (``x``, ``v``, ``a``, ``force``), the
    RK4 nodes (for the maximum crush) and the first node's acceleration and force."""

    x: np.ndarray
    v: np.ndarray
    a: np.ndarray
    force: np.ndarray
    separation_velocity_mps: float
    a_first: float
    f_first: float
    t_nodes: np.ndarray
    x_nodes: np.ndarray
    v_nodes: np.ndarray
    extra: dict[str, np.ndarray] = field(default_factory=dict)


def hermite(t: np.ndarray, tn: np.ndarray, y: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of nodes (tn, y, dy/dt) at t (inside [tn0, tn-1])."""
    j = np.clip(np.searchsorted(tn, t, side="right") - 1, 0, tn.size - 2)
    h = tn[j + 1] - tn[j]
    s = (t - tn[j]) / h
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y[j] + (s3 - 2 * s2 + s) * h * dy[j]
            + (-2 * s3 + 3 * s2) * y[j + 1] + (s3 - s2) * h * dy[j + 1])


def free_oscillator(tau: np.ndarray, q0: float, qd0: float, k: float, c: float, m: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """q, q', q'' of m q'' + c q' + k q = 0 from (q0, qd0) at tau = 0 (exact)."""
    if c * c < 4.0 * k * m * (1.0 - 1e-9):
        # underdamped (the engine mounts always are): the real closed form, a third of the
        # eigen-decomposition's cost in an objective that runs it hundreds of times
        wn2, sig = k / m, 0.5 * c / m
        wd = math.sqrt(wn2 - sig * sig)
        decay = np.exp(-sig * tau)
        co, si = np.cos(wd * tau), np.sin(wd * tau)
        q = decay * (q0 * co + (qd0 + sig * q0) / wd * si)
        qd = decay * (qd0 * co - (sig * qd0 + wn2 * q0) / wd * si)
        return q, qd, -(k * q + c * qd) / m
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    lam, V = np.linalg.eig(A)
    if abs(lam[0] - lam[1]) < 1e-9 * max(1.0, abs(lam[0])):   # critical: perturb (harmless)
        A[1, 1] *= 1.0 + 1e-7
        lam, V = np.linalg.eig(A)
    w = np.linalg.solve(V, np.array([q0, qd0], complex))
    e = np.exp(np.outer(tau, lam)) * w
    s = e @ V.T
    q, qd = s[:, 0].real, s[:, 1].real
    return q, qd, -(k * q + c * qd) / m


def free_motion(tt: np.ndarray, x0: float, v0: float, drag_mps2: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x, v, a after separation from (x0, v0): constant velocity, or with a drag opposing the
    motion a constant deceleration until the body stops, then rest (exact)."""
    if drag_mps2 <= 0.0 or v0 == 0.0:
        return x0 + v0 * tt, np.full(tt.size, v0), np.zeros(tt.size)
    a = -np.sign(v0) * drag_mps2
    t_stop = -v0 / a
    moving = tt < t_stop
    ts = np.minimum(tt, t_stop)
    return (x0 + v0 * ts + 0.5 * a * ts * ts, np.where(moving, v0 + a * ts, 0.0),
            np.where(moving, a, 0.0))


def cumtrapz0(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Trapezoidal integral of y from t = 0 (0 before it, the first sample >= 0 as anchor)."""
    out = np.zeros_like(y)
    i0 = int(np.searchsorted(t, 0.0 - 1e-12))
    if i0 < t.size:
        seg = y[i0:]
        out[i0:] = np.concatenate([[0.0], np.cumsum(0.5 * (seg[1:] + seg[:-1])
                                                    * np.diff(t[i0:]))])
    return out
