"""The CG acceleration of a recorded test: which accelerometers, averaged how, lever arm."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.frames import lever_arm_acceleration, yaw_only
from crash_pipeline.core.record import CrashTest

__all__ = ["cg_acceleration", "cg_channel_plan", "raw_longitudinal_accel"]


def cg_acceleration(test: CrashTest, cfc: int,
                    filtered: Mapping[str, np.ndarray] | None = None
                    ) -> tuple[np.ndarray, np.ndarray | None, str]:
    """CFC-filtered body x (and y, if measured) acceleration of the CG, and how it was formed.

    ``filtered``: the test's channels already filtered at this ``cfc``, by channel name
    (``accel1_x_mps2``, ``gyro_z_radps``, ...; the analysis keeps them), so that they are not
    filtered again; a channel missing from it is filtered here.

    - Two accelerometers at the same place, or placed symmetrically about the CG (r2 = -r1):
      their mean. For a rigid body the rotation terms are linear in r, so the symmetric mean
      is exactly the CG acceleration; and the two noises are independent, so the mean halves
      their power.
    - Otherwise accelerometer 1, corrected for its lever arm where the yaw rate is measured:
      a_cg = a_s - alpha x r - omega x (omega x r) with omega = (0, 0, r) (planar; roll and pitch
      rates are not measured and are not invented). Filtering comes first, as ISO 6487 B.2.1
      asks before non-linear operations (omega² r).
    """
    rate = test.sample_rate_hz
    done = filtered or {}

    def filt_of(name: str, samples: np.ndarray) -> np.ndarray:
        # a copy: the result is the caller's to change, the analysis' channels are not
        return np.array(done[name]) if name in done else cfc_filter(samples, rate, cfc)

    axes = [a for a in ("x", "y") if a in test.accel_axes]
    r1 = np.asarray(test.params.sensor1_position_m)
    r2 = np.asarray(test.params.sensor2_position_m)
    filt = {a: filt_of(f"accel1_{a}_mps2", test.accel(a, 1)) for a in axes}
    if test.accel2_mps2 is not None and (np.allclose(r1, r2) or np.allclose(r1, -r2)):
        filt = {a: 0.5 * (filt[a] + filt_of(f"accel2_{a}_mps2", test.accel(a, 2)))
                for a in axes}
        source = "mean of accelerometers 1 and 2"
        r = 0.5 * (r1 + r2)
    else:
        source = "accelerometer 1"
        r = r1
    if np.any(r[:2] != 0.0):
        if "z" in test.gyro_axes:
            w = filt_of("gyro_z_radps", test.gyro("z"))
            rel = lever_arm_acceleration(yaw_only(w), yaw_only(np.gradient(w, test.t_s)), r)
            filt["x"] = filt["x"] - rel[:, 0]
            if "y" in filt:
                filt["y"] = filt["y"] - rel[:, 1]
            source += f", lever arm r = {r.tolist()} m corrected with the yaw rate"
        else:
            source += f" at r = {r.tolist()} m, not corrected (no yaw rate measured)"
    return filt["x"], filt.get("y"), source


def cg_channel_plan(test: CrashTest) -> tuple[list[str], list[float] | None]:
    """Which x channels :func:`cg_acceleration` averages, and the lever arm r (m) it corrects
    for with the yaw rate (None when it does not correct).

    The node pipeline's kinematics node forms the same CG signal from these.
    """
    r1 = np.asarray(test.params.sensor1_position_m)
    r2 = np.asarray(test.params.sensor2_position_m)
    if test.accel2_mps2 is not None and (np.allclose(r1, r2) or np.allclose(r1, -r2)):
        r = 0.5 * (r1 + r2)
        names = ["accel1_x_mps2", "accel2_x_mps2"]
    else:
        r = r1
        names = ["accel1_x_mps2"]
    lever = bool(np.any(r[:2] != 0.0) and "z" in test.gyro_axes)
    return names, [float(v) for v in r] if lever else None


def raw_longitudinal_accel(test: CrashTest) -> np.ndarray:
    """Unfiltered body-x acceleration for the pulse fits (mean of both sensors when both exist)."""
    a1 = test.accel("x", 1)
    return a1 if test.accel2_mps2 is None else 0.5 * (a1 + test.accel("x", 2))
