"""The planar contact baseline in the diagnosis: the objective of an oblique or side impact.

The same selection machinery as the 1D case (:mod:`.select`) runs on a *stacked* problem: the
body-x and body-y CG accelerations, each filtered like the record and divided by its own noise
level, are concatenated, so chi^2, the information criterion, the plausibility checks and the
held-out blocks see both channels at once. The model is the two-corner rigid-barrier contact
model (:mod:`crash_pipeline.core.models.planar_contact`); effects enter through their object
hooks: force terms on both contact elements, Coulomb friction, a later contact, drag outside
the contact and sensor terms on both channels.

A barrier on the car's right (negative impact angle) is handled as its mirror image: y and the
yaw rate change sign, and each effect mirrors its own parameters back for the report.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from crash_pipeline.core import effects as fx
from crash_pipeline.core.diagnosis.data import Mismatch, Noise
from crash_pipeline.core.diagnosis.locate import locate
from crash_pipeline.core.diagnosis.noise import estimate_noise
from crash_pipeline.core.diagnosis.problem import ProblemBase
from crash_pipeline.core.effects.force_law import force_law
from crash_pipeline.core.effects.registry import ordered
from crash_pipeline.core.models.planar_contact import PlanarVehicle, simulate_planar_contact
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
from crash_pipeline.errors import CrashInputError

CHANNELS = ("x", "y")
#: the planar baseline's discrepancy as a fraction of its own acceleration (noise model)
MODEL_DISCREPANCY = 0.05
#: a pulse of the record: resultant CFC 60 acceleration above this (5 ms mean)
PULSE_G = 1.0
#: how long before a secondary contact the objective ends (the CFC 60 filter's reach)
SECONDARY_MARGIN_S = 0.01
#: RK4 step of the diagnosis' simulations: 0.5 ms resolves contact frequencies up to
#: ~100 Hz to far below the noise, at half the cost of the model's default
STEP_S = 5e-4


@dataclass(frozen=True)
class PlanarDiagnosisData:
    """An oblique recording as the planar diagnosis needs it (SI; ``t_s`` from contact).

    Accelerations are body-frame CG accelerations; ``mirrored``: the record was mirrored
    (barrier on the right), y and the yaw rate here are already sign-flipped."""

    t_s: np.ndarray
    accel_x_mps2: np.ndarray        # comparison class (CFC 60)
    accel_y_mps2: np.ndarray
    accel_x_hf_mps2: np.ndarray     # integration class (CFC 180)
    accel_y_hf_mps2: np.ndarray
    yaw_rate_radps: np.ndarray      # CFC 180
    sample_rate_hz: float
    mass_kg: float
    v0_mps: float
    impact_angle_deg: float         # > 0 (after mirroring)
    vehicle: PlanarVehicle
    max_crush_m: float = math.nan   # the baseline's maximum front-corner penetration
    t_max_crush_s: float = math.nan
    event_window_s: float = 0.25
    comparison_cfc: int = 60
    mirrored: bool = False
    geometry_note: str = ""
    notes: list[str] = field(default_factory=list)
    #: start of a later contact the baseline does not make (None: none); the objective ends
    #: SECONDARY_MARGIN_S before it
    secondary_contact_s: tuple[float, float] | None = None


@dataclass(frozen=True)
class PlanarEffectResponse:
    """The extended planar model on the data's time base: what the accelerometers read."""

    t_s: np.ndarray
    accel_x_mps2: np.ndarray
    accel_y_mps2: np.ndarray
    contact: object                 # the PlanarContactResult

    @property
    def accel_mps2(self) -> np.ndarray:
        """Both channels stacked (x then y), the layout of the objective."""
        return np.concatenate([self.accel_x_mps2, self.accel_y_mps2])


def simulate_planar(data: PlanarDiagnosisData, t_s: np.ndarray, k: float, c: float,
                    effects: Mapping[str, Mapping[str, float]],
                    signals: fx.Signals) -> PlanarEffectResponse:
    """The planar contact model extended by ``effects`` on ``t_s`` (s from stated contact)."""
    active = ordered(effects)
    if any("planar_contact" not in e.baselines for e in active):
        raise CrashInputError("diagnosis", "effect(s) "
                              f"{[e.name for e in active if 'planar_contact' not in e.baselines]}"
                              " do not extend the planar contact model")
    tau = mu = before = after = 0.0
    terms: dict[str, float] = {}
    for e in active:
        p = effects[e.name]
        tau += e.contact_delay_s(p)
        mu += e.friction_coefficient(p)
        terms.update(e.force_terms(p))
        b, a = e.drag_mps2(p)
        before += b
        after += a
    factory = (lambda kk, cc: force_law(kk, cc, **terms)) if terms else None  # type: ignore
    t_model = np.asarray(t_s, float) - tau
    r = simulate_planar_contact(data.vehicle, data.v0_mps, data.impact_angle_deg, k, c,
                                t_model, friction_mu=mu, force_law_factory=factory,
                                step_s=STEP_S)
    ax, ay = r.ax_cg_mps2.copy(), r.ay_cg_mps2.copy()
    if before > 0.0:
        ax[t_model < 0.0] -= before        # approaching along the heading
    if after > 0.0:
        # from contact on: the tyres roll (or brake) between and during the contacts too,
        # small against the contact forces but not in the gap before the tail slap
        free = t_model >= 0.0
        speed = np.hypot(r.vx_body_mps[free], r.vy_body_mps[free])
        speed[speed == 0.0] = 1.0
        ax[free] -= after * r.vx_body_mps[free] / speed
        ay[free] -= after * r.vy_body_mps[free] / speed
    channels = {"x": ax, "y": ay}
    for e in active:
        e.measure(channels, np.asarray(t_s, float), effects[e.name], signals)
    return PlanarEffectResponse(np.asarray(t_s, float), channels["x"], channels["y"], r)


def free_yaw_damping_per_s(t_s: np.ndarray, yaw_rate_radps: np.ndarray, ax_mps2: np.ndarray,
                           ay_mps2: np.ndarray, min_s: float = 0.02,
                           min_rate_radps: float = 0.2) -> float:
    """The tyres' yaw damping 1/tau from the record alone: where the car is free of the
    barrier (after contact, resultant CFC 60 acceleration below 0.3 g for at least ``min_s``)
    the measured yaw rate decays as exp(-t / tau); the slope of ln|r| over those stretches,
    pooled (0 when there is none, or when it does not decay). Only free stretches are used, so
    that no contact effect (friction, a softer tail) can pass into it."""
    t = np.asarray(t_s, float)
    r = np.asarray(yaw_rate_radps, float)
    dt = float(np.median(np.diff(t)))
    w = max(1, int(round(0.005 / dt)))
    kern = np.ones(w) / w
    mag = np.hypot(np.convolve(ax_mps2, kern, "same"), np.convolve(ay_mps2, kern, "same"))
    free = (t > 0.0) & (mag < 0.3 * G) & (np.abs(r) > min_rate_radps)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], free.astype(np.int8), [0]])))
    sxx = sxy = 0.0
    for i0, i1 in zip(edges[::2], edges[1::2], strict=True):
        i0, i1 = i0 + w, i1 - w                   # clear of the filter's reach at both ends
        if i1 - i0 < int(round(min_s / dt)) or np.any(np.diff(np.sign(r[i0:i1]))):
            continue
        tt = t[i0:i1] - t[i0:i1].mean()
        lr = np.log(np.abs(r[i0:i1]))
        sxx += float(tt @ tt)
        sxy += float(tt @ (lr - lr.mean()))
    if sxx == 0.0:
        return 0.0
    return max(0.0, -sxy / sxx)


def secondary_contact_s(t_s: np.ndarray, ax_mps2: np.ndarray, ay_mps2: np.ndarray,
                        model_force_n: np.ndarray) -> tuple[float, float] | None:
    """(start, end) (s from contact) of the record's first pulse after the baseline's last
    contact, or None. Such a later contact (the car swinging back into the barrier) depends on all
    that came before and on the tyres, which the model has not got: no catalogue effect is
    judged on it, so the objective ends before it."""
    t = np.asarray(t_s, float)
    dt = float(np.median(np.diff(t)))
    w = max(1, int(round(0.005 / dt)))
    kern = np.ones(w) / w
    mag = np.hypot(np.convolve(ax_mps2, kern, "same"), np.convolve(ay_mps2, kern, "same"))
    pushing = np.flatnonzero(np.asarray(model_force_n) > 0.0)
    if pushing.size == 0:
        return None
    t_last = float(t[pushing[-1]])
    # the record's pulse that overlaps the model's last contact has to end first
    after = t > t_last
    quiet = after & (mag < PULSE_G * G)
    if not np.any(quiet):
        return None
    t_quiet = float(t[np.argmax(quiet)])
    later = np.flatnonzero((t > t_quiet) & (mag >= PULSE_G * G))
    if not later.size:
        return None
    i0 = int(later[0])
    ends = np.flatnonzero(mag[i0:] < PULSE_G * G)
    i1 = i0 + int(ends[0]) if ends.size else t.size - 1
    return float(t[i0]), float(t[i1])


class PlanarFitProblem(ProblemBase):
    """Simulate, filter and compare both channels on the fit domain (stacked x then y)."""

    baseline = "planar_contact"
    #: a planar simulation costs ~10 x a 1D one: optimise from the best start only, and cap
    #: the optimiser (each evaluation is p + 1 simulations with the numerical Jacobian)
    screen_starts = True
    max_nfev = 25
    #: a forward step must remove half the excess: with a quarter, small lever arms and clock
    #: offsets joined on clean tests to take up what the two-corner car cannot be
    min_share = 0.5
    #: each sample crossing of the contact instant is a step in the objective
    #: (docs/decisions.md): a clock fitted on it is not weighed against its look-alike
    contact_instant_continuous = False

    def __init__(self, data: PlanarDiagnosisData, domain_end_s: float, pre_s: float,
                 fit_rate_hz: float) -> None:
        sel = self._domain(data, domain_end_s, pre_s, fit_rate_hz)
        n = self.t.size
        self.n = n
        idx1 = np.arange(0, n, self.dec)
        self.idx = np.concatenate([idx1, idx1 + n])
        self.t_fit = np.concatenate([self.t[idx1], self.t[idx1]])
        self.a60 = np.concatenate([np.asarray(data.accel_x_mps2, float)[sel],
                                   np.asarray(data.accel_y_mps2, float)[sel]])
        self.a180 = np.concatenate([np.asarray(data.accel_x_hf_mps2, float)[sel],
                                    np.asarray(data.accel_y_hf_mps2, float)[sel]])
        self.yaw = np.asarray(data.yaw_rate_radps, float)[sel]
        self.yaw_acc = np.gradient(self.yaw, self.t)
        self.signals = fx.Signals(self.yaw, self.yaw_acc)
        ev = (self.t >= 0.0) & (self.t <= data.event_window_s)
        self.event = np.concatenate([ev, ev])
        self.w = np.ones(2 * n)
        self.mask = np.ones(self.idx.size, bool)

    def simulate(self, k: float, c: float, effects: Mapping[str, Mapping[str, float]]
                 ) -> PlanarEffectResponse:
        self.n_sims += 1
        return simulate_planar(self.data, self.t, k, c, effects, self.signals)

    def filtered(self, accel: np.ndarray) -> np.ndarray:
        # both channels in one call (rows filtered alike, the same floats as one by one)
        return self.comparison_filter(np.reshape(accel, (2, self.n))).reshape(2 * self.n)

    # -- the steps that differ from the 1D problem ----------------------------------------------
    def _view(self, i: int) -> SimpleNamespace:
        s = slice(i * self.n, (i + 1) * self.n)
        return SimpleNamespace(t=self.t, fs=self.fs, dec=self.dec, a60=self.a60[s],
                               a180=self.a180[s], idx=np.arange(0, self.n, self.dec),
                               data=self.data)

    def estimate_noise(self, b60: np.ndarray, b180: np.ndarray) -> Noise:
        """Each channel's own sigma(t), stacked."""
        parts = []
        for i in range(len(CHANNELS)):
            s = slice(i * self.n, (i + 1) * self.n)
            parts.append(estimate_noise(self._view(i), b60[s], b180[s]))  # type: ignore
        n = int(self.idx.size)
        corr = parts[0].corr_samples
        sigma = np.concatenate([q.sigma_mps2 for q in parts])
        # the lumped model's own discrepancy: a two-corner rigid car has no tyres, no side
        # bulge, no yaw damping, so it cannot be exact to the noise during contact; a
        # fraction of its own pulse is added in quadrature, so that what it cannot be does
        # not pass for a catalogue effect
        sigma = np.sqrt(sigma ** 2 + (MODEL_DISCREPANCY * b60) ** 2)
        return Noise(sigma_mps2=sigma,
                     sigma_rest_mps2=float(np.mean([q.sigma_rest_mps2 for q in parts])),
                     sigma_crash_median_mps2=float(np.nanmean(
                         [q.sigma_crash_median_mps2 for q in parts])),
                     corr_samples=corr, n=n, n_eff=n / corr,
                     method="per channel (x, y): " + parts[0].method
                     + f" + {MODEL_DISCREPANCY:.0%} of the baseline's acceleration (the lumped"
                     " model's discrepancy)")

    def locate(self, b60: np.ndarray, sigma: np.ndarray, z_locate: float) -> list[Mismatch]:
        out: list[Mismatch] = []
        for i, ch in enumerate(CHANNELS):
            s = slice(i * self.n, (i + 1) * self.n)
            out += locate(self._view(i), b60[s], sigma[s], z_locate=z_locate,  # type: ignore
                          t_max_crush_s=self.data.t_max_crush_s, channel=f"accel_{ch}_cfc60")
        return out

    def extra_mismatch(self, base_resp) -> list[Mismatch]:
        return []

    def ringing_hz(self, b60: np.ndarray) -> float:
        return math.nan

    def sparse_regression(self, k: float, c: float) -> dict[str, float]:
        return {}

    def caveats(self, k0: float, k_floor: float) -> list[str]:
        out = list(self.data.notes)
        if self.data.geometry_note:
            out.append(self.data.geometry_note)
        return out
