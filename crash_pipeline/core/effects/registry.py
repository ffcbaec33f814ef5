"""The catalogue: every effect, in the order of the documented catalogue."""

from __future__ import annotations

from crash_pipeline.core.effects.accel_bias import AccelBias
from crash_pipeline.core.effects.barrier_friction import BarrierFriction
from crash_pipeline.core.effects.base import Effect
from crash_pipeline.core.effects.hysteresis import Hysteresis
from crash_pipeline.core.effects.rate_damping import RateDamping
from crash_pipeline.core.effects.rolling_resistance import RollingResistance
from crash_pipeline.core.effects.second_mass import SecondMass
from crash_pipeline.core.effects.sensor_lever_arm import SensorLeverArm
from crash_pipeline.core.effects.soft_onset import SoftOnset
from crash_pipeline.core.effects.stiffness_hardening import StiffnessHardening
from crash_pipeline.core.effects.time_offset import TimeOffset
from crash_pipeline.errors import CrashInputError

CATALOGUE: dict[str, Effect] = {e.name: e for e in (
    Hysteresis(), StiffnessHardening(), RateDamping(), SoftOnset(), SecondMass(), AccelBias(),
    SensorLeverArm(), TimeOffset(), RollingResistance(), BarrierFriction())}


def register(effect: Effect) -> None:
    """Add an effect to the catalogue (for extensions outside the package)."""
    CATALOGUE[effect.name] = effect


def effect(name: str) -> Effect:
    """The catalogue entry ``name`` (a CrashInputError naming the catalogue if unknown)."""
    try:
        return CATALOGUE[name]
    except KeyError:
        raise CrashInputError("effects", f"unknown effect {name!r}; the catalogue is "
                                         f"{', '.join(CATALOGUE)}") from None


def names_for(baseline: str) -> tuple[str, ...]:
    """The effects that extend ``baseline``, in catalogue order."""
    return tuple(n for n, e in CATALOGUE.items() if baseline in e.baselines)


def ordered(names) -> list[Effect]:
    """The effects ``names`` in catalogue order (the order their terms are applied in)."""
    wanted = set(names)
    unknown = wanted - set(CATALOGUE)
    if unknown:
        raise CrashInputError("effects.simulate", f"unknown effect(s) {sorted(unknown)}")
    return [e for n, e in CATALOGUE.items() if n in wanted]
