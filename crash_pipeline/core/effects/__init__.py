"""The effect catalogue: physical extensions of the baseline models, one class per module.

Each effect (:class:`~.base.Effect`) declares its parameters with bounds and a neutral value,
its term in the model, its plausibility checks and its words; :mod:`.registry` lists them and
:func:`simulate` runs the 1D Kelvin model extended by any combination of them. Pure numpy; no
files, no ROS. The method is described in docs/method.md.
"""

from __future__ import annotations

from collections.abc import Mapping

from crash_pipeline.core.effects.base import Effect, ParamSpec, Signals, TestScale
from crash_pipeline.core.effects.kelvin_extended import (
    EffectResponse,
    simulate,
    simulate_accel,
)
from crash_pipeline.core.effects.registry import CATALOGUE, effect, names_for, register

__all__ = [
    "CATALOGUE",
    "EFFECTS",
    "Effect",
    "EffectResponse",
    "ParamSpec",
    "Signals",
    "TestScale",
    "effect",
    "names_for",
    "param_specs",
    "register",
    "simulate",
    "simulate_accel",
]

#: the names of the 1D catalogue, in order
EFFECTS = names_for("kelvin")


def param_specs(name: str, *, k_n_per_m: float, c_ns_per_m: float, mass_kg: float,
                v0_mps: float, max_crush_m: float, baseline: str = "kelvin"
                ) -> tuple[ParamSpec, ...]:
    """Bounds and start values of effect ``name``, scaled to the test (baseline k, c, m, v0,
    measured maximum crush). Bounds are physical-plausibility limits, not fitting aids."""
    k = float(k_n_per_m)
    return effect(name).specs(scale(k, c_ns_per_m, mass_kg, v0_mps, max_crush_m, baseline))


def scale(k_n_per_m: float, c_ns_per_m: float, mass_kg: float, v0_mps: float,
          max_crush_m: float, baseline: str = "kelvin") -> TestScale:
    """The test's scale for the effects' bounds (a tiny crush and damping floored)."""
    k = float(k_n_per_m)
    return TestScale(k_n_per_m=k, c_ns_per_m=max(float(c_ns_per_m), 1e-6 * k),
                     mass_kg=float(mass_kg), v0_mps=float(v0_mps),
                     max_crush_m=max(float(max_crush_m), 1e-3), baseline=baseline)


def complete_params(name: str, params: Mapping[str, float], mass_kg: float) -> dict[str, float]:
    """The free parameters of ``name`` plus its derived ones."""
    return effect(name).complete(params, mass_kg)
