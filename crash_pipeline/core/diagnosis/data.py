"""The diagnosis' inputs and results (plain data)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

MISMATCH_KINDS = ("timing", "size", "shape", "rebound", "post-crash drift", "pre-impact",
                  "secondary contact")


@dataclass(frozen=True)
class DiagnosisData:
    """The recording as the diagnosis needs it (SI; ``t_s`` from the stated contact)."""

    t_s: np.ndarray                 # whole record, seconds from the stated contact
    accel_mps2: np.ndarray          # CG body-x acceleration, CFC 60 (comparison channel)
    accel_hf_mps2: np.ndarray       # the same at CFC 180 (integration class)
    velocity_mps: np.ndarray        # integrated from contact (CFC 180)
    crush_m: np.ndarray
    sample_rate_hz: float
    mass_kg: float
    v0_mps: float
    max_crush_m: float
    t_max_crush_s: float
    yaw_rate_radps: np.ndarray | None = None   # CFC 180 yaw rate (None: no yaw gyro)
    yaw_note: str = ""
    event_window_s: float = 0.25
    comparison_cfc: int = 60
    vehicle_stops: bool = True
    impact_angle_deg: float = 0.0


@dataclass
class Noise:
    sigma_mps2: np.ndarray          # on the fit domain (full rate)
    sigma_rest_mps2: float
    sigma_crash_median_mps2: float
    corr_samples: float             # L, in decimated samples
    n: int                          # decimated samples in the domain
    n_eff: float
    method: str


@dataclass
class Mismatch:
    channel: str
    t_start_s: float
    t_end_s: float
    kind: str
    note: str
    peak_sigma: float
    mean_residual_g: float


@dataclass
class CandidateFit:
    effects: tuple[str, ...]
    k_n_per_m: float
    c_ns_per_m: float
    params: dict[str, dict[str, float]]
    chi2: float                     # sum of squared normalised residuals (decimated)
    chi2_eff: float                 # chi2 / L
    n_params: int
    delta_ic: float = math.nan      # against the baseline refit (positive: better)
    delta_chi2_eff: float = math.nan
    plausible: bool = True
    checks: list[str] = field(default_factory=list)
    standard_errors: dict[str, float] = field(default_factory=dict)
    effect_rms_sigma: float = math.nan
    rms_accel_g: float = math.nan   # RMS of the (filtered) residual on the event window
    success: bool = True
    nfev: int = 0
    wall_time_s: float = 0.0
    holdout: dict[str, float] = field(default_factory=dict)
    at_bound: list[str] = field(default_factory=list)
    #: effects of the fit that it cannot say are there: every parameter at neutral, none
    #: determined (SE above the distance from neutral), or a contribution below the noise
    unresolved: list[str] = field(default_factory=list)
    #: effects of the fit that fail one of their own checks (the unresolved ones among them)
    rejected: list[str] = field(default_factory=list)
    #: plausible, or present and above the noise though failing a check (its parameters not
    #: pinned, a bound, its own physics): the record can be read as this fit even though the
    #: fit cannot be selected (a sensor is then not blamed first)
    explains_record: bool = True
    #: significant and plausible, but not chosen first: it fits the event window worse than
    #: the baseline or the fit it extends (its gain lies in the rest phases)
    fits_crash_worse: bool = False
    #: effects already accepted (outside the contact) that the fit carries along; ``effects``
    #: are the candidate's own, judged against the fit of ``context`` alone
    context: tuple[str, ...] = ()

    @property
    def name(self) -> str:
        return "+".join(self.effects) if self.effects else "kelvin"


@dataclass
class DiagnosisResult:
    baseline_k_n_per_m: float
    baseline_c_ns_per_m: float
    noise: Noise
    mismatch: list[Mismatch]
    baseline_refit: CandidateFit
    candidates: list[CandidateFit]          # single effects, best first
    combinations: list[CandidateFit]        # joint fits tried
    selected: tuple[str, ...]
    final: CandidateFit
    not_candidates: dict[str, str]
    sindy: dict[str, float]
    explanation: str
    t_domain_s: np.ndarray
    data_accel_mps2: np.ndarray             # CFC 60 data on the domain
    baseline_accel_mps2: np.ndarray         # CFC 60-filtered baseline model on the domain
    final_accel_mps2: np.ndarray            # CFC 60-filtered final model on the domain
    settings: dict[str, float]
    wall_time_s: float = 0.0
    caveats: list[str] = field(default_factory=list)
    baseline: str = "kelvin"

