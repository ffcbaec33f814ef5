"""``soft_onset``: the contact force builds up over the first centimetres of crush."""

from __future__ import annotations

from collections.abc import Mapping

from crash_pipeline.core.effects.base import Effect, ParamSpec, TestScale


class SoftOnset(Effect):
    """The whole contact force (spring and damper) is scaled by s(x) = 3u^2 - 2u^3,
    u = x / x_on, over the first ``onset_m`` x_on of crush (neutral 0: the Kelvin jump c v0
    at contact)."""

    name = "soft_onset"
    physics = ("a soft start of the crush: bumper cover, foam and the gap to the first stiff "
               "member let the force build up over the first centimetres instead of jumping "
               "to c v0 at contact")
    presence = ("onset_m",)
    baselines = ("kelvin", "planar_contact")

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        # at low severity a bumper's foam can be as long as the crush the CG sees
        top = min(0.2, 1.2 * s.max_crush_m)
        return (ParamSpec("onset_m", 0.0, top, 0.2 * top, 0.0, "m", 0.02),)

    def starts(self, s: TestScale, ring_hz: float) -> list[dict[str, float]]:
        top = min(0.2, 1.2 * s.max_crush_m)
        # a ridge separates a short onset from a long one (which needs a stronger damper):
        # the long one is found only from a start beyond it (docs/decisions.md)
        return [{"onset_m": min(top, f * s.max_crush_m)} for f in (0.08, 0.32, 0.64, 0.96)]

    def force_terms(self, params: Mapping[str, float]) -> dict[str, float]:
        return {"onset_m": float(params["onset_m"])}

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        if params["onset_m"] >= 1.19 * s.max_crush_m:
            return [("onset well beyond the measured crush: not an onset", True)]
        return []

    def describe(self, params: Mapping[str, float]) -> str:
        return f"the force builds up over the first {params['onset_m'] * 100:.1f} cm of crush"
