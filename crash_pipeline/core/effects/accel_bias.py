"""``accel_bias``: a constant accelerometer offset over the whole record, rest included."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from crash_pipeline.core.effects.base import MEASUREMENT, Effect, ParamSpec, Signals, TestScale

_AXES = {"kelvin": ("x",), "planar_contact": ("x", "y")}
#: an offset below this drifts the velocity by under 2 cm/s over a 250 ms event, far below
#: what an impact speed is known to: not a finding
MIN_BIAS_MPS2 = 0.08


class AccelBias(Effect):
    """a_meas = a + b on every measured axis (``bias_x_mps2``, planar also ``bias_y_mps2``;
    neutral 0). Its sign does not depend on the direction of travel, which tells it from a
    drag (:mod:`.rolling_resistance`)."""

    name = "accel_bias"
    kind = MEASUREMENT
    shows_at_rest = True
    physics = ("a constant accelerometer zero offset (or tilt under gravity) that shifts the "
               "whole record, rest phases included, and makes the velocity drift")
    presence = ("bias_x_mps2", "bias_y_mps2")
    baselines = ("kelvin", "planar_contact")

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        return tuple(ParamSpec(f"bias_{a}_mps2", -5.0, 5.0, 0.0, 0.0, "m/s^2", 0.5)
                     for a in _AXES[s.baseline])

    def _apply(self, channels: dict[str, np.ndarray], params: Mapping[str, float],
               sign: float) -> None:
        for axis, a in channels.items():
            key = f"bias_{axis}_mps2"
            if key in params:
                a += sign * float(params[key])

    def measure(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
                params: Mapping[str, float], signals: Signals) -> None:
        self._apply(channels, params, 1.0)

    def correct(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
                params: Mapping[str, float], signals: Signals) -> None:
        self._apply(channels, params, -1.0)

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        size = float(np.hypot(params.get("bias_x_mps2", 0.0), params.get("bias_y_mps2", 0.0)))
        if size < MIN_BIAS_MPS2:
            return [(f"offset {size:.3f} m/s^2 drifts the velocity by under "
                     f"{MIN_BIAS_MPS2 * 0.25 * 100:.0f} cm/s over the event: not a finding",
                     True)]
        return []

    def mirror(self, params: Mapping[str, float]) -> dict[str, float]:
        return {k: -float(v) if k == "bias_y_mps2" else float(v) for k, v in params.items()}

    def describe(self, params: Mapping[str, float]) -> str:
        from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G

        return ", ".join(f"offset {a} {params[f'bias_{a}_mps2']:+.3f} m/s^2 "
                         f"({params[f'bias_{a}_mps2'] / G:+.4f} g)"
                         for a in ("x", "y") if f"bias_{a}_mps2" in params)
