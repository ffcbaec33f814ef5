"""``rolling_resistance``: outside the contact the car is slowed by a drag opposing its motion.

Rolling resistance and brakes: a constant deceleration opposite to the velocity before contact
and after separation, until the car stops. Unlike an accelerometer bias its sign follows the
direction of travel: negative (x) while the car runs into the barrier, positive while it
rebounds, zero once it stands.
"""

from __future__ import annotations

from collections.abc import Mapping

from crash_pipeline.core.effects.base import ENVIRONMENT, Effect, ParamSpec, TestScale

#: upper bound after separation: about 0.8 g, a locked-wheel stop on dry asphalt
MAX_DECEL_MPS2 = 8.0
#: upper bound before contact, 0.1 g: a test car runs into the barrier at its test speed,
#: towed or rolling free (rolling resistance and air drag are 0.01-0.03 g); it does not brake
MAX_APPROACH_DECEL_MPS2 = 0.98


class RollingResistance(Effect):
    """Decelerations ``before_mps2`` (approach) and ``after_mps2`` (after separation)
    opposing the velocity until the car stops (neutral 0)."""

    name = "rolling_resistance"
    kind = ENVIRONMENT
    physics = ("a drag opposite to the car's motion outside the contact (rolling resistance, "
               "brakes): it slows the car before contact and after separation until it stops, "
               "its sign following the direction of travel, unlike a sensor offset")
    presence = ("before_mps2", "after_mps2")
    baselines = ("kelvin", "planar_contact")

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        return (ParamSpec("before_mps2", 0.0, MAX_APPROACH_DECEL_MPS2, 0.1, 0.0, "m/s^2", 0.2),
                ParamSpec("after_mps2", 0.0, MAX_DECEL_MPS2, 0.3, 0.0, "m/s^2", 0.2))

    def starts(self, s: TestScale, ring_hz: float) -> list[dict[str, float]]:
        return [{"before_mps2": 0.05, "after_mps2": 0.3}, {"before_mps2": 0.0,
                                                           "after_mps2": 1.5}]

    def drag_mps2(self, params: Mapping[str, float]) -> tuple[float, float]:
        return float(params.get("before_mps2", 0.0)), float(params.get("after_mps2", 0.0))

    def describe(self, params: Mapping[str, float]) -> str:
        from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G

        return (f"drag {params['after_mps2']:.2f} m/s^2 ({params['after_mps2'] / G:.3f} g) "
                f"after separation, {params['before_mps2']:.2f} m/s^2 before contact")
