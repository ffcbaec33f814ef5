"""``sensor_lever_arm``: the accelerometer sits off its stated position while the car yaws."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from crash_pipeline.core.effects.base import MEASUREMENT, Effect, ParamSpec, Signals, TestScale

#: how exactly a sensor's mounting position is known: an offset below this is not a finding
MOUNTING_TOLERANCE_M = 0.01
#: on the planar baseline, tests without a lever arm read as one of up to 2.2 cm (the model's
#: own discrepancy: the mid-side contact and the unloading the two-corner car lacks); the
#: suites' true lever arms are 15 cm and more (docs/decisions.md)
PLANAR_DISCREPANCY_M = 0.03
#: ... and what a lever arm reads is an acceleration: at 13 m/s, where the car yaws half as
#: fast, the same discrepancy read as 4.4 cm, moving the model by 1.6 m/s^2 RMS; true lever
#: arms move it by 10-37 m/s^2 (docs/decisions.md)
PLANAR_DISCREPANCY_MPS2 = 3.0


class SensorLeverArm(Effect):
    """The sensor (or the stated CG) sits (dx, dy) away from where it is assumed. With the
    *measured* yaw rate r: a_x,meas = a_x - r' dy - r^2 dx, a_y,meas = a_y + r' dx - r^2 dy
    (``offset_x_m``, ``offset_y_m``; neutral 0). Needs a yaw gyro."""

    name = "sensor_lever_arm"
    kind = MEASUREMENT
    shows_at_rest = True
    physics = ("the accelerometer sits off the assumed point while the vehicle yaws, so it "
               "also reads yaw-acceleration and centripetal terms")
    presence = ("offset_x_m", "offset_y_m")
    baselines = ("kelvin", "planar_contact")

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        return (ParamSpec("offset_x_m", -2.0, 2.0, 0.0, 0.0, "m", 0.3),
                ParamSpec("offset_y_m", -2.0, 2.0, 0.0, 0.0, "m", 0.3))

    @staticmethod
    def _rates(t_s: np.ndarray, signals: Signals) -> tuple[np.ndarray, np.ndarray]:
        from crash_pipeline.errors import CrashInputError

        if signals.yaw_rate_radps is None:
            raise CrashInputError("effects.simulate", "sensor_lever_arm needs the measured yaw "
                                                      "rate (no yaw gyro: not a candidate)")
        r = np.asarray(signals.yaw_rate_radps, float)
        rd = (np.gradient(r, t_s) if signals.yaw_acc_radps2 is None
              else np.asarray(signals.yaw_acc_radps2, float))
        return r, rd

    def _apply(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
               params: Mapping[str, float], signals: Signals, sign: float) -> None:
        r, rd = self._rates(t_s, signals)
        dx, dy = float(params["offset_x_m"]), float(params["offset_y_m"])
        if "x" in channels:
            channels["x"] += sign * (-rd * dy - r * r * dx)
        if "y" in channels:
            channels["y"] += sign * (rd * dx - r * r * dy)

    def measure(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
                params: Mapping[str, float], signals: Signals) -> None:
        self._apply(channels, t_s, params, signals, 1.0)

    def correct(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
                params: Mapping[str, float], signals: Signals) -> None:
        self._apply(channels, t_s, params, signals, -1.0)

    def unavailable(self, t_s: np.ndarray, signals: Signals, min_yaw_rate_radps: float
                    ) -> str | None:
        if signals.yaw_rate_radps is None:
            return ("no yaw gyro measured: a lever-arm error cannot be modelled (it needs the "
                    "rotation), so it is not a candidate")
        after = np.asarray(signals.yaw_rate_radps)[t_s >= 0.0]
        peak = float(np.max(np.abs(after))) if after.size else 0.0
        if peak < min_yaw_rate_radps:
            return (f"the measured yaw rate stays below {min_yaw_rate_radps} rad/s (peak "
                    f"{peak:.3g}): no rotation, so no lever-arm signal")
        return None

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        off = float(np.hypot(params["offset_x_m"], params["offset_y_m"]))
        if off < MOUNTING_TOLERANCE_M:
            return [(f"lever arm {off * 100:.1f} cm, within the "
                     f"{MOUNTING_TOLERANCE_M * 100:.0f} cm "
                     "a sensor position is stated to: not a finding", True)]
        if s.baseline == "planar_contact" and off < PLANAR_DISCREPANCY_M:
            return [(f"lever arm {off * 100:.1f} cm, below the "
                     f"{PLANAR_DISCREPANCY_M * 100:.0f} cm that the planar model's own "
                     "discrepancy reads as: not a finding", True)]
        return []

    def min_contribution_mps2(self, baseline: str) -> float:
        return PLANAR_DISCREPANCY_MPS2 if baseline == "planar_contact" else 0.0

    def tolerance_check(self, params: Mapping[str, float], errors: Mapping[str, float]
                        ) -> str | None:
        x, y = float(params["offset_x_m"]), float(params["offset_y_m"])
        off = math.hypot(x, y)
        se = math.hypot(x * errors.get("offset_x_m", math.inf),
                        y * errors.get("offset_y_m", math.inf)) / off if off > 0.0 else math.inf
        if off - se < MOUNTING_TOLERANCE_M <= off:
            return (f"lever arm {off * 100:.1f} ± {se * 100:.1f} cm: not clearly beyond the "
                    f"{MOUNTING_TOLERANCE_M * 100:.0f} cm a sensor position is stated to")
        return None

    def mirror(self, params: Mapping[str, float]) -> dict[str, float]:
        return {k: -float(v) if k == "offset_y_m" else float(v) for k, v in params.items()}

    def describe(self, params: Mapping[str, float]) -> str:
        return (f"sensor offset dx = {params['offset_x_m']:+.2f} m, dy = "
                f"{params['offset_y_m']:+.2f} m from the stated position")
