"""Planar CG kinematics in the global frame from body accelerations and the yaw rate."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.frames._arrays import read_only
from crash_pipeline.core.frames.rotations import body_to_global_2d
from crash_pipeline.core.kinematics import integrate_from, yaw_angle
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G

__all__ = ["LOSS_OF_CONTACT_MPS2", "OBLIQUE_ANGLE_DEG", "PlanarKinematics",
           "integrate_planar", "loss_of_contact_index"]


@dataclass(frozen=True, eq=False)
class PlanarKinematics:
    """Planar CG kinematics in the global frame (seed ch. 5.1.1 and 6.1).

    Global frame: origin at the CG at contact, X the test's reference direction, Y to its left,
    Z up. As in seed 6.4 (v_x = v0·cos ψ, v_y = v0·sin ψ): for a frontal test (ψ = 0) X is the
    barrier normal; for a road-safety-barrier test (EN 1317 style, ψ = 20°) X runs along the
    barrier face and the approach velocity has the normal component v0·sin ψ. At contact the
    vehicle heading is ``impact_angle_deg`` from X (counter-clockwise positive) and its velocity
    points along the heading (no side slip).
    Before contact the vehicle is taken to move uniformly: ``v = v_G(tc)``,
    ``p = v_G(tc)·(t - tc)``; pre-contact accelerations are not integrated.
    """

    t_s: NDArray[np.float64]
    yaw_rad: NDArray[np.float64]  # heading ψ from global X (impact angle + integrated yaw rate)
    ax_global_mps2: NDArray[np.float64]
    ay_global_mps2: NDArray[np.float64]
    vx_global_mps: NDArray[np.float64]
    vy_global_mps: NDArray[np.float64]
    x_global_m: NDArray[np.float64]
    y_global_m: NDArray[np.float64]
    vx_body_mps: NDArray[np.float64]  # global velocity expressed in body axes, R(ψ)^T v_G
    vy_body_mps: NDArray[np.float64]
    contact_time_s: float


def integrate_planar(
    t_s: ArrayLike,
    ax_body: ArrayLike,
    ay_body: ArrayLike,
    yaw_rate_radps: ArrayLike,
    v0_mps: float,
    impact_angle_deg: float,
    contact_time_s: float,
) -> PlanarKinematics:
    """Global planar velocity and position of the CG from body accelerations and yaw rate.

    ψ(t) = θ_impact + ∫_{tc}^{t} r dt; ``a_G = R(ψ)·a_B`` (accelerometer components are the full
    inertial acceleration in body axes, see the package docstring); ``v_G = v_G(tc) + ∫ a_G dt``;
    ``p_G = ∫ v_G dt`` (trapezoidal, from contact; seed ch. 6.1 "global representation").

    Parameters
    ----------
    t_s : sample times, s, strictly increasing.
    ax_body, ay_body : body-x/y acceleration at the CG, m/s² (lever-arm corrected if needed).
    yaw_rate_radps : body-z rate, rad/s (REP-103: positive turns left).
    v0_mps : speed at contact, m/s.
    impact_angle_deg : heading at contact from global X (see :class:`PlanarKinematics`), degrees.
    contact_time_s : contact instant on the ``t_s`` axis, s.
    """
    t = np.asarray(t_s, dtype=np.float64)
    ax = np.asarray(ax_body, dtype=np.float64)
    ay = np.asarray(ay_body, dtype=np.float64)
    r = np.asarray(yaw_rate_radps, dtype=np.float64)
    if not (ax.shape == ay.shape == r.shape == t.shape and t.ndim == 1):
        raise ValueError("integrate_planar: t_s, ax_body, ay_body, yaw_rate_radps must match")
    for name, arr in (("ax_body", ax), ("ay_body", ay), ("t_s", t)):
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: contains non-finite values")
    tc = float(contact_time_s)
    psi0 = math.radians(float(impact_angle_deg))
    psi = psi0 + yaw_angle(t, r, tc)
    agx, agy = body_to_global_2d(ax, ay, psi)
    v0x, v0y = float(v0_mps) * math.cos(psi0), float(v0_mps) * math.sin(psi0)
    vx = v0x + integrate_from(t, agx, tc)
    vy = v0y + integrate_from(t, agy, tc)
    before = t < tc
    vx[before], vy[before] = v0x, v0y
    x = integrate_from(t, vx, tc, y_at_t0=v0x)
    y = integrate_from(t, vy, tc, y_at_t0=v0y)
    x[before], y[before] = v0x * (t[before] - tc), v0y * (t[before] - tc)
    c, s = np.cos(psi), np.sin(psi)
    return PlanarKinematics(
        t_s=read_only(t),
        yaw_rad=read_only(psi),
        ax_global_mps2=read_only(agx),
        ay_global_mps2=read_only(agy),
        vx_global_mps=read_only(vx),
        vy_global_mps=read_only(vy),
        x_global_m=read_only(x),
        y_global_m=read_only(y),
        vx_body_mps=read_only(c * vx + s * vy),
        vy_body_mps=read_only(-s * vx + c * vy),
        contact_time_s=tc,
    )


#: smallest impact angle (deg) of a test against a barrier face: global X runs along the face
#: and Y is its normal (below it, a frontal test: X is the barrier normal)
OBLIQUE_ANGLE_DEG = 5.0
#: a CG acceleration across the barrier face above this (CFC 60) means the barrier still
#: pushes the car (rolling resistance acts along the velocity, nearly parallel to the face)
LOSS_OF_CONTACT_MPS2 = 0.5 * G


def loss_of_contact_index(pk: PlanarKinematics, sample_rate_hz: float, *,
                          threshold_mps2: float = LOSS_OF_CONTACT_MPS2,
                          cfc: int = 60) -> int | None:
    """The sample at which the car leaves the barrier face: the last one after contact where
    the CG acceleration along the face normal (global Y) exceeds ``threshold_mps2`` (None:
    none does). Meaningful for a barrier-face test (impact angle >= ``OBLIQUE_ANGLE_DEG``).

    The exit speed and angle of a roadside-barrier test are taken where the vehicle loses
    contact (EN 1317-2's exit conditions, MASH's exit angle). A contact can last well past a
    fixed event window (a car that slides along the face), and after it a drag along the
    velocity only slows the car. ``cfc``: the class the acceleration is filtered to first
    (ISO 6487's total-vehicle class by default).
    """
    ay = cfc_filter(np.asarray(pk.ay_global_mps2), sample_rate_hz, cfc)
    after = np.asarray(pk.t_s) >= pk.contact_time_s
    hits = np.flatnonzero(after & (np.abs(ay) > threshold_mps2))
    return int(hits[-1]) if hits.size else None
