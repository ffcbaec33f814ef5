"""Rotations body -> global: planar yaw, 3-D roll-pitch-yaw (Z-Y-X), Euler-angle rates.

One convention for the whole project: ``R = R_z(ψ)·R_y(θ)·R_x(φ)`` (seed Eq. 5.35), intrinsic
Z-Y-X, equal to SciPy ``Rotation.from_euler("ZYX", [yaw, pitch, roll])``; angles are passed
and returned in the order (roll, pitch, yaw). Matrices are written out (numpy for arrays, the
``*_scalar`` kernels on plain floats for ODE right-hand sides, where a SciPy ``Rotation`` per
call would cost ~100 µs); the inverse uses SciPy's ``Rotation``, and the tests check every
kernel against it.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crash_pipeline.core.frames._arrays import vec3

__all__ = [
    "body_to_global_2d",
    "body_to_global_3d",
    "euler_rates_from_body_rates",
    "euler_rates_scalar",
    "rotate_2d_scalar",
    "rotation_matrix_2d",
    "rotation_matrix_rpy",
    "rpy_from_rotation_matrix",
    "rpy_matrix_scalar",
]

#: |cos(pitch)| below which the Z-Y-X Euler rates are singular (gimbal lock).
GIMBAL_LOCK_COS = 1e-9


# --------------------------------------------------------------------------------------------
# planar (seed ch. 5.1.1)
# --------------------------------------------------------------------------------------------


def rotation_matrix_2d(yaw_rad: ArrayLike) -> NDArray[np.float64]:
    """Planar rotation body -> global ``[[cos ψ, -sin ψ], [sin ψ, cos ψ]]`` (seed Eq. 5.1).

    Scalars give (2, 2); arrays of shape (N,) give (N, 2, 2).
    """
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)


def body_to_global_2d(
    ax_body: ArrayLike, ay_body: ArrayLike, yaw_rad: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rotate planar body-axis components into the global frame (seed Eq. 5.1, 5.4, 5.6).

    ``[a_X, a_Y] = R(ψ) [a_x, a_y]`` (:func:`rotation_matrix_2d`). With accelerometer
    components (which already are ``v̇_x - ψ̇ v_y`` and ``v̇_y + ψ̇ v_x``) this is exactly seed
    Eq. 5.6. Works element-wise on arrays of equal (broadcastable) shape.
    """
    ax = np.asarray(ax_body, dtype=np.float64)
    ay = np.asarray(ay_body, dtype=np.float64)
    psi = np.asarray(yaw_rad, dtype=np.float64)
    c, s = np.cos(psi), np.sin(psi)
    return c * ax - s * ay, s * ax + c * ay


def rotate_2d_scalar(yaw_rad: float, x: float, y: float) -> tuple[float, float]:
    """:func:`body_to_global_2d` for one float vector (ODE right-hand sides)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return c * x - s * y, s * x + c * y


# --------------------------------------------------------------------------------------------
# 3-D (seed ch. 5.2.1)
# --------------------------------------------------------------------------------------------


def rotation_matrix_rpy(
    roll_rad: ArrayLike, pitch_rad: ArrayLike, yaw_rad: ArrayLike
) -> NDArray[np.float64]:
    """Body → global rotation ``R = R_z(ψ)·R_y(θ)·R_x(φ)`` (seed Eq. 5.35, 5.41).

    Intrinsic Z-Y-X (yaw, then pitch about the new y, then roll about the newest x), the
    aerospace/vehicle "roll-pitch-yaw" convention; equal to SciPy
    ``Rotation.from_euler("ZYX", [yaw, pitch, roll])``, which is 7x slower and rounds
    differently (the 3D fits downstream are sensitive to the last bit). Scalars give (3, 3);
    broadcastable arrays of shape S give S + (3, 3). The expanded product corrects the seed's
    Eq. 5.39/5.49: its (3,1) entry must be ``-sin θ``, its (2,2) entry
    ``cos ψ cos φ + sin ψ sin θ sin φ``.
    """
    phi, th, psi = np.broadcast_arrays(np.asarray(roll_rad, dtype=np.float64),
                                       np.asarray(pitch_rad, dtype=np.float64),
                                       np.asarray(yaw_rad, dtype=np.float64))
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(th), np.sin(th)
    cp, sp = np.cos(psi), np.sin(psi)
    r = np.empty(phi.shape + (3, 3))
    r[..., 0, 0] = cp * ct
    r[..., 0, 1] = cp * st * sf - sp * cf
    r[..., 0, 2] = cp * st * cf + sp * sf
    r[..., 1, 0] = sp * ct
    r[..., 1, 1] = sp * st * sf + cp * cf
    r[..., 1, 2] = sp * st * cf - cp * sf
    r[..., 2, 0] = -st
    r[..., 2, 1] = ct * sf
    r[..., 2, 2] = ct * cf
    return r


def rpy_from_rotation_matrix(r: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`rotation_matrix_rpy`: (..., 3, 3) → (..., 3) as (roll, pitch, yaw).

    SciPy ``Rotation.from_matrix`` first takes the nearest rotation, so matrices that drifted
    from orthonormal (long products of steps) give the angles of that rotation. Pitch in
    [-π/2, π/2], roll and yaw in [-π, π]; at gimbal lock (|pitch| = π/2) roll is set to 0 and
    yaw carries the whole rotation about the vertical.
    """
    # imported here: scipy.spatial costs a node process ~0.5 s of start-up it rarely needs
    from scipy.spatial.transform import Rotation

    m = np.asarray(r, dtype=np.float64)
    with warnings.catch_warnings():
        # SciPy warns at gimbal lock and then applies the documented roll = 0 choice
        warnings.filterwarnings("ignore", message="Gimbal lock", category=UserWarning)
        zyx = Rotation.from_matrix(m.reshape(-1, 3, 3)).as_euler("ZYX")
    return zyx[:, ::-1].reshape(m.shape[:-2] + (3,))


def rpy_matrix_scalar(roll_rad: float, pitch_rad: float, yaw_rad: float) -> NDArray[np.float64]:
    """:func:`rotation_matrix_rpy` for three floats (ODE right-hand sides), as an array."""
    cf, sf = math.cos(roll_rad), math.sin(roll_rad)
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    cp, sp = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[cp * ct, cp * st * sf - sp * cf, sp * sf + cp * st * cf],
                     [sp * ct, cp * cf + sp * st * sf, sp * st * cf - cp * sf],
                     [-st, ct * sf, ct * cf]])


def body_to_global_3d(
    a_body: ArrayLike, roll_rad: ArrayLike, pitch_rad: ArrayLike, yaw_rad: ArrayLike
) -> NDArray[np.float64]:
    """Global components ``a_G = R(φ, θ, ψ)·a_B`` of (N, 3) body vectors (seed Eq. 5.41).

    Accelerometer components need no ``ω × v`` terms (package docstring). Angles: scalars or
    (N,) arrays.
    """
    a = vec3("a_body", a_body)
    r = rotation_matrix_rpy(roll_rad, pitch_rad, yaw_rad)
    if r.ndim == 2:
        return a @ r.T
    if a.ndim != 2 or r.shape[0] != a.shape[0]:
        raise ValueError("body_to_global_3d: a_body (N, 3) and angles (N,) must match")
    return np.einsum("nij,nj->ni", r, a)


# --------------------------------------------------------------------------------------------
# Euler-angle rates
# --------------------------------------------------------------------------------------------


def _euler_rates(sin: Callable, cos: Callable, tan: Callable, phi, th, p, q, r):
    """The Z-Y-X kinematic equations, once, for ``math`` (floats) or ``numpy`` (arrays)."""
    sf, cf = sin(phi), cos(phi)
    u = q * sf + r * cf
    return p + u * tan(th), q * cf - r * sf, u / cos(th)


def euler_rates_from_body_rates(
    roll_rad: ArrayLike, pitch_rad: ArrayLike, omega_body_radps: ArrayLike
) -> NDArray[np.float64]:
    """Z-Y-X Euler-angle rates (φ̇, θ̇, ψ̇) from body rates ω_B = (p, q, r).

    φ̇ = p + (q sin φ + r cos φ) tan θ;  θ̇ = q cos φ - r sin φ;  ψ̇ = (q sin φ + r cos φ)/cos θ.
    Singular at θ = ±π/2 (gimbal lock): raises ValueError when |cos θ| < 1e-9.
    """
    phi = np.asarray(roll_rad, dtype=np.float64)
    th = np.asarray(pitch_rad, dtype=np.float64)
    w = vec3("omega_body_radps", omega_body_radps)
    if np.any(np.abs(np.cos(th)) < GIMBAL_LOCK_COS):
        raise ValueError("euler_rates_from_body_rates: pitch at ±90° (gimbal lock)")
    rates = _euler_rates(np.sin, np.cos, np.tan, phi, th, w[..., 0], w[..., 1], w[..., 2])
    return np.stack(rates, axis=-1)


def euler_rates_scalar(
    roll_rad: float, pitch_rad: float, p: float, q: float, r: float
) -> tuple[float, float, float]:
    """:func:`euler_rates_from_body_rates` for floats (ODE right-hand sides, RK4 stages)."""
    if abs(math.cos(pitch_rad)) < GIMBAL_LOCK_COS:
        raise ValueError("Euler-angle rates: pitch reached ±90° (gimbal lock)")
    return _euler_rates(math.sin, math.cos, math.tan, roll_rad, pitch_rad, p, q, r)
