"""The objective: simulate a candidate model, filter it like the record, compare."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from crash_pipeline.core import effects as fx
from crash_pipeline.core.cfc import CFCFilter
from crash_pipeline.core.diagnosis.data import DiagnosisData
from crash_pipeline.errors import CrashInputError


def domain_selection(t_s: np.ndarray, domain_end_s: float, pre_s: float) -> np.ndarray:
    """The fit domain: up to ``pre_s`` before the stated contact to ``domain_end_s`` after."""
    t = np.asarray(t_s, float)
    sel = (t >= max(float(t[0]), -pre_s)) & (t <= domain_end_s)
    if np.count_nonzero(sel & (t >= 0.0)) < 50:
        raise CrashInputError("diagnosis", "fewer than 50 samples after contact")
    return sel


class ProblemBase:
    """What every baseline's problem shares: the filtered model and the weighted residual on
    the decimated samples of the objective (``idx``, ``w``, ``mask``)."""

    def _domain(self, data, domain_end_s: float, pre_s: float, fit_rate_hz: float
                ) -> np.ndarray:
        """Set the fit domain's time base and decimation; returns its selection."""
        t = np.asarray(data.t_s, float)
        sel = domain_selection(t, domain_end_s, pre_s)
        self.data = data
        self.sel = sel
        self.t = t[sel]
        self.fs = float(data.sample_rate_hz)
        self.dec = max(1, int(round(self.fs / fit_rate_hz)))
        self.n_sims = 0
        # designed once: the objective filters every simulated response
        self.comparison_filter = CFCFilter(self.fs, data.comparison_cfc)
        return sel

    def model60(self, k: float, c: float, effects) -> np.ndarray:
        return self.filtered(self.simulate_accel(k, c, effects))

    def simulate_accel(self, k: float, c: float, effects) -> np.ndarray:
        """The simulated accelerometer channel(s) (what :meth:`model60` filters)."""
        return self.simulate(k, c, effects).accel_mps2

    def resid(self, m60: np.ndarray) -> np.ndarray:
        r = (m60 - self.a60)[self.idx] * self.w[self.idx]
        return r[self.mask]


class FitProblem(ProblemBase):
    """Simulate, filter and compare on the fit domain (the 1D Kelvin baseline)."""

    baseline = "kelvin"
    #: optimise from every start (a 1D simulation is cheap)
    screen_starts = False
    #: cap of the optimiser's evaluations per fit
    max_nfev = 1000
    #: share of the excess chi^2 a forward step must remove
    min_share = 0.25
    #: the response is continuous in the contact instant (a contact between two samples is
    #: smeared over that interval), so a fitted clock offset can be weighed against its
    #: look-alike (select._preferred)
    contact_instant_continuous = True

    def __init__(self, data: DiagnosisData, domain_end_s: float, pre_s: float,
                 fit_rate_hz: float) -> None:
        sel = self._domain(data, domain_end_s, pre_s, fit_rate_hz)
        self.idx = np.arange(0, self.t.size, self.dec)
        self.t_fit = self.t[self.idx]
        self.a60 = np.asarray(data.accel_mps2, float)[sel]
        self.a180 = np.asarray(data.accel_hf_mps2, float)[sel]
        self.yaw = None if data.yaw_rate_radps is None else np.asarray(data.yaw_rate_radps,
                                                                       float)[sel]
        self.yaw_acc = None if self.yaw is None else np.gradient(self.yaw, self.t)
        self.signals = fx.Signals(self.yaw, self.yaw_acc)
        self.event = (self.t >= 0.0) & (self.t <= data.event_window_s)
        self.w = np.ones(self.t.size)
        self.mask = np.ones(self.idx.size, bool)      # decimated samples in the objective

    def simulate(self, k: float, c: float, effects: Mapping[str, Mapping[str, float]]):
        self.n_sims += 1
        return fx.simulate(self.t, self.data.mass_kg, self.data.v0_mps, k, c, effects,
                           yaw_rate_radps=self.yaw, yaw_acc_radps2=self.yaw_acc)

    def simulate_accel(self, k: float, c: float, effects: Mapping[str, Mapping[str, float]]
                       ) -> np.ndarray:
        self.n_sims += 1
        return fx.simulate_accel(self.t, self.data.mass_kg, self.data.v0_mps, k, c, effects,
                                 yaw_rate_radps=self.yaw, yaw_acc_radps2=self.yaw_acc)

    def filtered(self, accel: np.ndarray) -> np.ndarray:
        return self.comparison_filter(accel)



    # -- the steps that depend on the baseline (see planar.PlanarFitProblem) --------------------
    def estimate_noise(self, b60: np.ndarray, b180: np.ndarray):
        from crash_pipeline.core.diagnosis.noise import estimate_noise

        return estimate_noise(self, b60, b180)

    def locate(self, b60: np.ndarray, sigma: np.ndarray, z_locate: float):
        from crash_pipeline.core.diagnosis.locate import locate

        return locate(self, b60, sigma, z_locate=z_locate, t_max_crush_s=self.data.t_max_crush_s)

    def extra_mismatch(self, base_resp) -> list:
        """The velocity channel: the rebound at the end of the event window."""
        from crash_pipeline.core.diagnosis.locate import velocity_mismatch

        dv = velocity_mismatch(self, base_resp)
        return [] if dv is None else [dv]

    def ringing_hz(self, b60: np.ndarray) -> float:
        from crash_pipeline.core.diagnosis.locate import ringing_hz

        return ringing_hz(self, b60)

    def sparse_regression(self, k: float, c: float) -> dict[str, float]:
        from crash_pipeline.core.diagnosis.sindy import sindy_residual_force

        return sindy_residual_force(self, k, c)

    def caveats(self, k0: float, k_floor: float) -> list[str]:
        data = self.data
        out = []
        if k0 < 0.01 * k_floor:
            out.append(f"Caution: the baseline has almost no spring (k = {k0:.3g} N/m): it is "
                       "not a Kelvin crush pulse, so the catalogue is attributed against a "
                       "degenerate reference.")
        if not data.vehicle_stops or abs(data.impact_angle_deg) > 5.0:
            oblique = abs(data.impact_angle_deg) > 5
            out.append(f"This is {'an oblique' if oblique else 'a'} test (impact angle "
                       f"{data.impact_angle_deg:g} deg"
                       f"{', the vehicle does not stop' if not data.vehicle_stops else ''}): "
                       "the body-x channel is not a 1D barrier crush"
                       + ("; the planar contact baseline needs the lateral acceleration and "
                          "the yaw rate, which this record lacks." if oblique else "."))
        return out
