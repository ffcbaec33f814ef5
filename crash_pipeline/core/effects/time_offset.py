"""``time_offset``: the record's time zero is not the contact instant."""

from __future__ import annotations

import math
from collections.abc import Mapping

from crash_pipeline.core.effects.base import MEASUREMENT, Effect, ParamSpec, TestScale

#: how exactly a test's contact instant is known (a tape switch, or the trigger crossing of a
#: pulse that builds up over the first millimetres): an offset below this is not a finding
CONTACT_TOLERANCE_S = 0.001


class TimeOffset(Effect):
    """True contact at t = tau after the stated one: every state is shifted,
    a_meas(t) = a(t - tau) (``offset_s``; neutral 0)."""

    name = "time_offset"
    kind = MEASUREMENT
    physics = ("the record's time zero is not the contact instant: the whole response is "
               "shifted in time")
    presence = ("offset_s",)
    baselines = ("kelvin", "planar_contact")

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        return (ParamSpec("offset_s", -0.015, 0.015, 0.0, 0.0, "s", 0.003),)

    def starts(self, s: TestScale, ring_hz: float) -> list[dict[str, float]]:
        return [{"offset_s": -0.003}, {"offset_s": 0.0}, {"offset_s": 0.003}]

    def contact_delay_s(self, params: Mapping[str, float]) -> float:
        return float(params.get("offset_s", 0.0))

    def look_alikes(self, params: Mapping[str, float]) -> tuple[str, ...]:
        # a late clock delays the whole response; a force that builds up over the first
        # v0 tau of crush does the same but for the first milliseconds' shape
        return ("soft_onset",) if params.get("offset_s", 0.0) > 0.0 else ()

    def screen_with_element(self, start: Mapping[str, float]) -> bool:
        # an early clock (the pulse starts before the stated contact) has no look-alike in
        # the car, and the baseline element, fitted from the stated contact, is distorted by
        # it: its starts are screened with the element following
        return start.get("offset_s", 0.0) < 0.0

    def start_limits(self, start: Mapping[str, float]) -> dict[str, tuple[float, float]]:
        # ... and its fit stays an early clock: a late one has to win at the reference
        return {"offset_s": (-0.015, 0.0)} if start.get("offset_s", 0.0) < 0.0 else {}

    def tolerance_check(self, params: Mapping[str, float], errors: Mapping[str, float]
                        ) -> str | None:
        tau, se = abs(float(params["offset_s"])), errors.get("offset_s", math.inf)
        if tau - se < CONTACT_TOLERANCE_S <= tau:
            return (f"time offset {params['offset_s'] * 1e3:+.2f} ± {se * 1e3:.2f} ms: not "
                    f"clearly beyond the {CONTACT_TOLERANCE_S * 1e3:.0f} ms a contact instant "
                    "is known to")
        return None

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        if abs(params["offset_s"]) > 0.0145:
            return [("time offset at its 15 ms bound", True)]
        if abs(params["offset_s"]) < CONTACT_TOLERANCE_S:
            return [(f"time offset {params['offset_s'] * 1e3:+.2f} ms, within the "
                     f"{CONTACT_TOLERANCE_S * 1e3:.0f} ms a contact instant is known to: "
                     "not a finding", True)]
        return []

    def describe(self, params: Mapping[str, float]) -> str:
        return f"true contact {params['offset_s'] * 1e3:+.2f} ms after the stated one"
