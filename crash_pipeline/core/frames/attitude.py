"""Attitude from body rates: Euler angles by RK4, rotation matrices by exact rotation steps.

Both integrate the same convention (:mod:`crash_pipeline.core.frames.rotations`):

- :func:`integrate_euler_angles` integrates the Z-Y-X kinematic equations forward and
  backward from the contact instant of a record (measured gyro channels).
- :func:`integrate_attitude` composes exact rotations ``expm([ω h]×)`` step by step from
  t = 0 and holds the initial attitude before it (the models' time base, no gimbal
  singularity).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crash_pipeline.core.frames._arrays import vec3
from crash_pipeline.core.frames.rotations import euler_rates_scalar, rotation_matrix_rpy
from crash_pipeline.core.native import as_double_ptr, kernel

__all__ = ["integrate_attitude", "integrate_euler_angles"]


def _rk4_path(
    times: NDArray[np.float64], rates: NDArray[np.float64], y0: tuple[float, float, float]
) -> NDArray[np.float64]:
    """RK4 over a grid with body rates linearly interpolated between grid points."""
    out = np.empty((times.size, 3))
    y = list(y0)
    out[0] = y
    tl = times.tolist()
    wl = rates.tolist()  # plain floats: the step loop is scalar, numpy scalars are slower here
    for i in range(len(tl) - 1):
        h = tl[i + 1] - tl[i]
        w0 = wl[i]
        w1 = wl[i + 1]
        wm = [0.5 * (w0[j] + w1[j]) for j in range(3)]  # linear interpolation at the midpoint
        k1 = euler_rates_scalar(y[0], y[1], *w0)
        k2 = euler_rates_scalar(*(y[j] + 0.5 * h * k1[j] for j in range(2)), *wm)
        k3 = euler_rates_scalar(*(y[j] + 0.5 * h * k2[j] for j in range(2)), *wm)
        k4 = euler_rates_scalar(*(y[j] + h * k3[j] for j in range(2)), *w1)
        y = [y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]) for j in range(3)]
        out[i + 1] = y
    return out


def integrate_euler_angles(
    t_s: ArrayLike,
    omega_body_radps: ArrayLike,
    contact_time_s: float,
    initial_rpy_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> NDArray[np.float64]:
    """Roll, pitch, yaw (N, 3), rad, by integrating the Euler-angle kinematic equations.

    ``(φ̇, θ̇, ψ̇) = E(φ, θ)·ω_B`` (:func:`euler_rates_from_body_rates`), classical RK4 with the
    sampled body rates linearly interpolated between samples; integrated forward and backward
    from the contact instant, where the angles equal ``initial_rpy_rad``. Unmeasured rate axes
    should be passed as 0. With only a yaw gyro and zero roll/pitch this reduces to
    :func:`crash_pipeline.core.kinematics.yaw_angle`.
    """
    t = np.asarray(t_s, dtype=np.float64)
    w = vec3("omega_body_radps", omega_body_radps)
    if w.ndim != 2 or w.shape[0] != t.size or t.ndim != 1:
        raise ValueError("integrate_euler_angles: omega_body_radps must be (N, 3) matching t_s")
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise ValueError("t_s: need >= 2 strictly increasing samples")
    tc = float(contact_time_s)
    if not (t[0] <= tc <= t[-1]):
        raise ValueError(f"contact_time_s={tc!r} outside the record")
    wc = np.array([np.interp(tc, t, w[:, j]) for j in range(3)])
    ic = int(np.searchsorted(t, tc, side="left"))  # first sample >= tc
    y0 = tuple(float(v) for v in initial_rpy_rad)
    out = np.empty((t.size, 3))
    # Forward grid tc, t[ic], t[ic+1], ...; backward grid tc, t[ic-1], ..., t[0].
    fwd_t = np.concatenate(([tc], t[ic:]))
    fwd_w = np.vstack((wc, w[ic:]))
    # A contact on a sample gives a zero-length first step, which RK4 passes through unchanged.
    out[ic:] = _rk4_path(fwd_t, fwd_w, y0)[1:]
    if ic > 0:
        bwd_t = np.concatenate(([tc], t[ic - 1 :: -1]))
        bwd_w = np.vstack((wc, w[ic - 1 :: -1]))
        bwd = _rk4_path(bwd_t, bwd_w, y0)
        out[:ic] = bwd[1:][::-1]
    return out


def integrate_attitude(
    t_s: ArrayLike, initial_rpy_rad: ArrayLike | Sequence[float], omega_body_radps: ArrayLike
) -> NDArray[np.float64]:
    """Body → global rotation R(t) (N, 3, 3) from body rates (N, 3), starting at t = 0.

    ``R[n+1] = R[n]·expm([ω_mid h]×)`` with the mid-step rate (Rodrigues' formula): exact for a
    rate that is constant over the step. Before t = 0 R is the initial attitude
    ``R(roll, pitch, yaw)``. Put 0 for unmeasured axes. The step loop runs in C
    (core/native/attitude.c) when it is built; :func:`_attitude_steps` is its reference, and
    both give the same floats.
    """
    t = np.asarray(t_s, dtype=np.float64)
    w_b = np.asarray(omega_body_radps, dtype=np.float64).reshape(t.size, 3)
    att0 = np.asarray(initial_rpy_rad, dtype=np.float64).reshape(3)
    n = t.size
    R = np.empty((n, 3, 3))
    i0 = int(np.searchsorted(t, 0.0))
    R0 = rotation_matrix_rpy(att0[0], att0[1], att0[2])
    R[:i0] = R0
    wk = np.array([np.interp(0.0, t, w_b[:, j]) for j in range(3)])
    tp = np.ascontiguousarray(t[i0:])
    wp = np.ascontiguousarray(w_b[i0:])
    lib = kernel("attitude")
    if lib is None:
        R[i0:] = _attitude_steps(tp, wp, R0, wk)
    elif n > i0:
        out = np.empty((n - i0, 3, 3))
        lib.attitude_steps(as_double_ptr(tp), as_double_ptr(wp), ctypes.c_long(n - i0),
                           as_double_ptr(np.ascontiguousarray(R0)), as_double_ptr(wk),
                           as_double_ptr(out))
        R[i0:] = out
    return R


def _attitude_steps(
    t: NDArray[np.float64], w: NDArray[np.float64], R0: NDArray[np.float64],
    w0: NDArray[np.float64]
) -> NDArray[np.float64]:
    """R at the samples ``t`` (all >= 0) from ``R0`` and the rate ``w0`` at t = 0 (plain floats).

    A step of ``h = t[i] - t_prev > 0`` rotates by the mid-step rate; the reference of
    ``attitude.c``, written out element by element in its operation order.
    """
    r = R0.ravel().tolist()
    tk = 0.0
    wx, wy, wz = w0.tolist()
    rows = []
    for ti, (ax, ay, az) in zip(t.tolist(), w.tolist(), strict=True):
        h = ti - tk
        if h > 0.0:
            r = _rotate(r, 0.5 * (wx + ax) * h, 0.5 * (wy + ay) * h, 0.5 * (wz + az) * h)
            tk, wx, wy, wz = ti, ax, ay, az
        rows.append(r)
    return np.array(rows, dtype=np.float64).reshape(t.size, 3, 3)


def _rotate(r: list[float], px: float, py: float, pz: float) -> list[float]:
    """``r·expm([p]×)`` (r row-major, 9 floats) by Rodrigues' formula, written out.

    ``I + sin(a) K + (1 - cos(a)) K²`` with ``K = [p/a]×``, ``a = |p|``; explicit sums rather
    than BLAS products, whose rounding depends on the CPU's kernel.
    """
    ang = math.sqrt(px * px + py * py + pz * pz)
    if ang < 1e-300:
        return r
    kx, ky, kz = px / ang, py / ang, pz / ang
    s = math.sin(ang)
    c1 = 1.0 - math.cos(ang)
    m0 = 1.0 + c1 * (-(kz * kz) - ky * ky)
    m1 = c1 * (kx * ky) - s * kz
    m2 = c1 * (kx * kz) + s * ky
    m3 = c1 * (kx * ky) + s * kz
    m4 = 1.0 + c1 * (-(kz * kz) - kx * kx)
    m5 = c1 * (ky * kz) - s * kx
    m6 = c1 * (kx * kz) - s * ky
    m7 = c1 * (ky * kz) + s * kx
    m8 = 1.0 + c1 * (-(ky * ky) - kx * kx)
    q = []
    for a0, a1, a2 in (r[0:3], r[3:6], r[6:9]):
        q += (a0 * m0 + a1 * m3 + a2 * m6, a0 * m1 + a1 * m4 + a2 * m7,
              a0 * m2 + a1 * m5 + a2 * m8)
    return q
