"""``barrier_friction``: Coulomb friction along the barrier face at the contacts (planar)."""

from __future__ import annotations

from collections.abc import Mapping

from crash_pipeline.core.effects.base import FORCE, Effect, ParamSpec, TestScale

#: a tangential force below this share of the normal force is not a finding. The two-corner
#: model's own discrepancy reads as a friction of up to ~0.06 on the bench's clean oblique
#: tests (a mid-side contact it lacks, an estimated geometry); a transducer's transverse
#: sensitivity at ISO 6487's 5 % limit reads as less than 0.01 (both measured, see
#: docs/decisions.md). Sheet metal sliding on a steel or concrete barrier is 0.2-0.5.
MIN_FRICTION_MU = 0.1


class BarrierFriction(Effect):
    """Tangential force mu N opposing the sliding of each contact along the barrier face
    (``mu``; neutral 0): it slows the car along the barrier and turns it less."""

    name = "barrier_friction"
    kind = FORCE
    physics = ("friction along the barrier face: while the corners slide along the barrier a "
               "Coulomb force mu N opposes the sliding, slowing the car along the barrier and "
               "reducing its yaw")
    presence = ("mu",)
    baselines = ("planar_contact",)

    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        return (ParamSpec("mu", 0.0, 1.2, 0.2, 0.0, "-", 0.1),)

    def starts(self, s: TestScale, ring_hz: float) -> list[dict[str, float]]:
        # friction and contact stiffness trade off (a rougher barrier needs a stiffer car to
        # give the same lateral pulse): start also from stiffer elements
        return [{"mu": 0.1}, {"mu": 0.3, "k_scale": 1.6, "c_scale": 0.7},
                {"mu": 0.5, "k_scale": 2.2, "c_scale": 0.7}]

    def friction_coefficient(self, params: Mapping[str, float]) -> float:
        return float(params["mu"])

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        if params["mu"] < MIN_FRICTION_MU:
            return [(f"mu = {params['mu']:.3f}, below the {MIN_FRICTION_MU:g} that the "
                     "planar model's own discrepancy reads as: not a finding", True)]
        return []

    def describe(self, params: Mapping[str, float]) -> str:
        return f"friction coefficient mu = {params['mu']:.2f} along the barrier face"
