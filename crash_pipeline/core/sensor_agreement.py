"""Do two accelerometers agree with their stated positions? A check without any vehicle model.

Two accelerometers on one rigid body differ only by the rotation terms of their relative
position d = r1 - r2: with the yaw rate w (planar motion, roll and pitch not measured),

    a1_x - a2_x = -w' d_y - w^2 d_x,      a1_y - a2_y = w' d_x - w^2 d_y.

So the measured difference, less the stated positions' share, is the error of d by least
squares on (-w^2, -w') and (w', -w^2), with a constant per axis (the two transducers' bias
difference). No contact force, friction or crush law enters: vehicle physics cannot make two
rigidly mounted accelerometers disagree, only a position (or orientation) error can.
docs/method.md ("Do the two accelerometers agree?") gives the measurements behind the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AGREEMENT_TOLERANCE_M", "MIN_YAW_RATE_RADPS", "SensorAgreement", "sensor_agreement"]

#: relative offsets below this are not a finding: on the bench's oblique tests without a
#: displaced sensor the estimate stays within 1.6 cm (transverse sensitivity, ringing that
#: differs between the two mounting points), against 21-73 cm true displacements
AGREEMENT_TOLERANCE_M = 0.03
#: the rotation terms carry the information: below this peak yaw rate nothing is measured
MIN_YAW_RATE_RADPS = 0.5
#: the difference is fitted at about this rate (CFC 60 samples closer than that are not
#: independent)
_FIT_RATE_HZ = 200.0


@dataclass(frozen=True)
class SensorAgreement:
    """Accelerometer 1's position relative to accelerometer 2, measured minus stated."""

    relative_offset_m: tuple[float, float]   # (dx, dy), body axes
    standard_error_m: tuple[float, float]    # from the fit's residual (a lower bound)
    residual_rms_mps2: float
    tolerance_m: float

    @property
    def offset_m(self) -> float:
        return float(np.hypot(*self.relative_offset_m))

    @property
    def consistent(self) -> bool:
        """Within the tolerance (and three standard errors) of the stated positions."""
        se = float(np.hypot(*self.standard_error_m))
        return self.offset_m <= max(self.tolerance_m, 3.0 * se)


def sensor_agreement(t_s: np.ndarray, accel1_xy_mps2: np.ndarray, accel2_xy_mps2: np.ndarray,
                     yaw_rate_radps: np.ndarray, sensor1_position_m, sensor2_position_m,
                     contact_time_s: float, window_s: float, sample_rate_hz: float
                     ) -> SensorAgreement | None:
    """The check over ``contact_time_s - 50 ms .. + window_s`` of filtered (n, 2) body x/y
    accelerations of both transducers and the yaw rate on ``t_s``; None when the car does not
    rotate enough there (peak yaw rate below ``MIN_YAW_RATE_RADPS``)."""
    t = np.asarray(t_s, float)
    a1, a2 = np.asarray(accel1_xy_mps2, float), np.asarray(accel2_xy_mps2, float)
    w = np.asarray(yaw_rate_radps, float)
    sel = (t >= contact_time_s - 0.05) & (t <= contact_time_s + window_s)
    if np.count_nonzero(sel) < 10 or np.max(np.abs(w[sel])) < MIN_YAW_RATE_RADPS:
        return None
    wd = np.gradient(w, t)
    d = np.subtract(sensor1_position_m, sensor2_position_m)[:2]
    rest = a1 - a2
    rest[:, 0] -= -wd * d[1] - w * w * d[0]
    rest[:, 1] -= wd * d[0] - w * w * d[1]
    idx = np.flatnonzero(sel)[::max(1, int(round(sample_rate_hz / _FIT_RATE_HZ)))]
    n = idx.size
    design = np.zeros((2 * n, 4))
    design[:n, 0], design[:n, 1], design[:n, 2] = -w[idx] ** 2, -wd[idx], 1.0
    design[n:, 0], design[n:, 1], design[n:, 3] = wd[idx], -w[idx] ** 2, 1.0
    y = np.concatenate([rest[idx, 0], rest[idx, 1]])
    p, *_ = np.linalg.lstsq(design, y, rcond=None)
    res = y - design @ p
    s2 = float(res @ res) / max(1, 2 * n - 4)
    se = np.sqrt(np.diag(s2 * np.linalg.pinv(design.T @ design)))
    return SensorAgreement(relative_offset_m=(float(p[0]), float(p[1])),
                           standard_error_m=(float(se[0]), float(se[1])),
                           residual_rms_mps2=float(np.sqrt(s2)), tolerance_m=AGREEMENT_TOLERANCE_M)
