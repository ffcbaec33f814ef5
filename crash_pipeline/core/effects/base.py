"""What an effect of the diagnosis catalogue is: an object that declares its parameters, its
term in the model, its plausibility checks and its sentence for the explanation.

An effect is a physical extension of a baseline model with a *neutral* parameter value at which
the extended model is the baseline again, so the models are nested and an information criterion
can compare them. Each concrete effect is one class in one module of this package; the
registry (:mod:`.registry`) lists them. Nothing outside an effect's module refers to it by name.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

__all__ = ["Effect", "ParamSpec", "Signals", "TestScale"]

#: kinds of effect, by where the term enters the model
FORCE = "force"              # the contact force law (per contact element)
STRUCTURE = "structure"      # the mechanical system itself (an extra body)
MEASUREMENT = "measurement"  # the recorded signal, not the vehicle
ENVIRONMENT = "environment"  # forces on the vehicle outside the barrier contact


@dataclass(frozen=True)
class ParamSpec:
    """One extra parameter of an effect: physical name, bounds, start and neutral value."""

    name: str
    lower: float
    upper: float
    start: float
    neutral: float
    unit: str = ""
    scale: float = 0.0      # typical magnitude (1 % of it counts as "at neutral"); 0: the span


@dataclass(frozen=True)
class TestScale:
    """The figures of one test that an effect's bounds and start values scale with."""

    k_n_per_m: float
    c_ns_per_m: float
    mass_kg: float
    v0_mps: float
    max_crush_m: float
    baseline: str = "kelvin"


@dataclass(frozen=True)
class Signals:
    """Measured signals on the model's time base that a measurement effect may need."""

    yaw_rate_radps: np.ndarray | None = None
    yaw_acc_radps2: np.ndarray | None = None


#: the rest before contact that a diagnosis reads ends this far before it (the CFC 60 filter's
#: reach of the pulse)
REST_MARGIN_S = 0.01
#: the least rest before contact, clear of that reach, in which an offset can be seen
MIN_REST_S = 0.005


class Effect:
    """Base class of the catalogue. Subclasses set the class attributes and override what
    applies to them; the defaults are the neutral behaviour (no term)."""

    name: ClassVar[str] = ""
    kind: ClassVar[str] = FORCE
    #: plain-language physics, completes "Missing physics: ..."
    physics: ClassVar[str] = ""
    #: parameters whose departure from neutral means the effect is there (others shape it)
    presence: ClassVar[tuple[str, ...]] = ()
    #: baseline models this effect extends
    baselines: ClassVar[tuple[str, ...]] = ("kelvin",)
    #: optimiser budget of a single-effect fit
    max_nfev: ClassVar[int] = 60

    @property
    def is_sensor_effect(self) -> bool:
        return self.kind == MEASUREMENT

    # -- parameters ---------------------------------------------------------------------------
    def specs(self, s: TestScale) -> tuple[ParamSpec, ...]:
        """Bounds and start values scaled to the test; bounds are plausibility limits."""
        raise NotImplementedError

    def starts(self, s: TestScale, ring_hz: float) -> list[dict[str, float]] | None:
        """Extra start points where the fit is known to be multi-modal (None: the specs')."""
        return None

    def complete(self, params: Mapping[str, float], mass_kg: float) -> dict[str, float]:
        """The free parameters plus any derived ones."""
        return {k: float(v) for k, v in params.items()}

    # -- model terms --------------------------------------------------------------------------
    def force_terms(self, params: Mapping[str, float]) -> dict[str, float]:
        """Keywords of :func:`.force_law.force_law` this effect sets (force effects)."""
        return {}

    def contact_delay_s(self, params: Mapping[str, float]) -> float:
        """How much later than stated the contact really is."""
        return 0.0

    def drag_mps2(self, params: Mapping[str, float]) -> tuple[float, float]:
        """Deceleration opposing the motion before contact and after separation."""
        return 0.0, 0.0

    def friction_coefficient(self, params: Mapping[str, float]) -> float:
        """Coulomb friction along the barrier face at the contacts (planar)."""
        return 0.0

    def measure(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
                params: Mapping[str, float], signals: Signals) -> None:
        """Add the effect's term to the simulated accelerometer ``channels`` (in place)."""

    def correct(self, channels: dict[str, np.ndarray], t_s: np.ndarray,
                params: Mapping[str, float], signals: Signals) -> None:
        """Remove the effect's term from recorded ``channels`` (in place; sensor effects)."""

    def mirror(self, params: Mapping[str, float]) -> dict[str, float]:
        """The parameters of the mirror-image test (y -> -y); most effects are symmetric."""
        return {k: float(v) for k, v in params.items()}

    # -- judgement ----------------------------------------------------------------------------
    def unavailable(self, t_s: np.ndarray, signals: Signals, min_yaw_rate_radps: float
                    ) -> str | None:
        """Why this effect cannot be a candidate for a record (None: it can)."""
        return None

    #: a sensor error that also reads where no contact force acts (rest, free flight): it
    #: must explain the record there too before it is blamed
    shows_at_rest: bool = False

    def look_alikes(self, params: Mapping[str, float]) -> tuple[str, ...]:
        """Vehicle-physics effects that a record cannot tell from this one with ``params``
        (a sensor effect is then not blamed while one of them explains the record too)."""
        return ()

    def screen_with_element(self, start: Mapping[str, float]) -> bool:
        """Whether a start of this effect is screened with the baseline element following it
        (a short k, c fit) rather than at the reference element: vehicle physics is, a sensor
        effect is not (it is blamed only on evidence that the car's physics was given every
        chance to explain; docs/decisions.md, Screening)."""
        return not self.is_sensor_effect

    def start_limits(self, start: Mapping[str, float]) -> dict[str, tuple[float, float]]:
        """Narrower bounds (by parameter name) for the fit from ``start``: a start screened
        on terms the others are not keeps to its own side (none: the specs' bounds)."""
        return {}

    def min_contribution_mps2(self, baseline: str) -> float:
        """The least RMS acceleration (m/s^2, both channels, over the event window) by which
        the effect must move the model on ``baseline`` to be a finding (0: no floor)."""
        return 0.0

    def tolerance_check(self, params: Mapping[str, float], errors: Mapping[str, float]
                        ) -> str | None:
        """Why a sensor error of ``params`` (standard errors ``errors``, by parameter name)
        is not clearly beyond what the record's stated set-up allows (None: it is)."""
        return None

    def physics_checks(self, params: Mapping[str, float], s: TestScale
                       ) -> list[tuple[str, bool]]:
        """Effect-specific physics: (message, fatal) pairs."""
        return []

    def describe(self, params: Mapping[str, float]) -> str:
        """The fitted parameters in words."""
        raise NotImplementedError
