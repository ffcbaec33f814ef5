"""Diagnose where and why the baseline model of one analysed test fails, and fix it.

Pure (no files, no ROS): an :class:`~crash_pipeline.workflow.analysis.Analysis` (and optionally its
baseline :class:`~crash_pipeline.workflow.identify.ModelResult`) in, a :class:`Diagnosis` out;
:func:`diagnosis_report` gives the ``diagnosis`` section of report.json (docs/commands.md) and
:func:`diagnosis_plot_data` the arrays for the plots. The method is in
:mod:`crash_pipeline.core.diagnosis`, the effect models in :mod:`crash_pipeline.core.effects`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from crash_pipeline.core import diagnosis as dx
from crash_pipeline.core import effects as fx
from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.cg import cg_acceleration
from crash_pipeline.core.effects.base import ENVIRONMENT
from crash_pipeline.core.kinematics import integrate_kinematics
from crash_pipeline.core.metrics import Comparison, compare
from crash_pipeline.core.record import CrashTest
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G
from crash_pipeline.workflow.analysis import Analysis
from crash_pipeline.workflow.config import AnalysisConfig
from crash_pipeline.workflow.identify import ModelResult, fit_kelvin


@dataclass
class Diagnosis:
    """The diagnosis of one test: the core result plus the before/after comparisons."""

    test_id: str
    result: dx.DiagnosisResult
    before: Comparison                # baseline (models.kelvin) on the event window, the model
    after: Comparison                 # CFC 60-filtered like the record (core/metrics.compare)
    before_unfiltered: Comparison     # as models.kelvin: raw model vs CFC 60 record
    after_unfiltered: Comparison
    t_event_s: np.ndarray
    baseline_response: fx.EffectResponse
    final_response: fx.EffectResponse
    data_accel_cfc60_mps2: np.ndarray
    data_velocity_mps: np.ndarray
    data_crush_m: np.ndarray
    explanation: str
    wall_time_s: float
    sample_rate_hz: float = 10_000.0
    comparison_cfc: int = 60
    corrected_kinematics: dict[str, Any] | None = None


def diagnosis_data(a: Analysis) -> dx.DiagnosisData:
    """What the core needs, from the analysis (times from the stated/detected contact)."""
    cfg = a.config
    return diagnosis_data_from_test(a.test, a.contact_time_s, a.impact_speed_mps,
                                    integration_cfc=cfg.integration_cfc,
                                    comparison_cfc=cfg.total_vehicle_cfc,
                                    event_window_s=cfg.event_window_s)


def diagnosis_data_from_test(test: CrashTest, contact_time_s: float, impact_speed_mps: float, *,
                             integration_cfc: int = 180, comparison_cfc: int = 60,
                             event_window_s: float = 0.25) -> dx.DiagnosisData:
    """The diagnosis inputs from the record itself, by the same functions as the analysis.

    The diagnosis node calls this on the record it has received, ``analyze`` through
    :func:`diagnosis_data`: the inputs are then identical to the bit, which the fits need
    (their results are determined only to the optimiser's tolerance, so two slightly different
    inputs would give visibly different secondary fits).
    """
    rate = test.sample_rate_hz
    ax60, _, _ = cg_acceleration(test, comparison_cfc)
    ax, _, _ = cg_acceleration(test, integration_cfc)
    k = integrate_kinematics(test.t_s, ax, impact_speed_mps, contact_time_s)
    yaw = None
    note = ""
    if "z" in test.gyro_axes:
        yaw = cfc_filter(test.gyro("z"), rate, integration_cfc)
    else:
        note = "no yaw gyro"
    return dx.DiagnosisData(
        t_s=test.t_s - contact_time_s, accel_mps2=ax60, accel_hf_mps2=ax,
        velocity_mps=np.asarray(k.velocity_mps), crush_m=np.asarray(k.crush_m),
        sample_rate_hz=float(rate), mass_kg=float(test.params.vehicle_mass_kg),
        v0_mps=float(impact_speed_mps), max_crush_m=float(k.max_crush_m),
        t_max_crush_s=float(k.t_max_crush_s), yaw_rate_radps=yaw, yaw_note=note,
        event_window_s=float(event_window_s), comparison_cfc=int(comparison_cfc),
        vehicle_stops=bool(math.isfinite(k.t_zero_velocity_s)),
        impact_angle_deg=float(test.params.impact_angle_deg))


def _compare(fs: float, cfc: int, window: np.ndarray, resp: fx.EffectResponse,
             ax60: np.ndarray, vel: np.ndarray, crush: np.ndarray, filtered: bool
             ) -> Comparison:
    acc = cfc_filter(resp.accel_mps2, fs, cfc) if filtered else resp.accel_mps2
    return compare(fs, model_accel_mps2=acc[window], data_accel_mps2=ax60[window],
                   model_vel_mps=resp.velocity_meas_mps[window], data_vel_mps=vel[window],
                   model_disp_m=resp.crush_meas_m[window], data_disp_m=crush[window])


def diagnose_analysis(a: Analysis, baseline: ModelResult | None = None, **kwargs) -> Diagnosis:
    """Run the diagnosis on one analysed test (``kwargs`` go to ``core.diagnosis.diagnose``):
    against the planar contact baseline for an oblique test, else the 1D Kelvin model."""
    from crash_pipeline.workflow.diagnose_planar import planar_reason

    k = c = 0.0
    if planar_reason(a.test) is None:
        if baseline is None:
            baseline = fit_kelvin(a, "output_error")
        k = float(baseline.identification.params["k_n_per_m"])
        c = float(baseline.identification.params["c_ns_per_m"])
    return diagnose_record(a.test, a.config, a.contact_time_s, a.impact_speed_mps, k, c,
                           **kwargs)


def diagnose_record(test: CrashTest, cfg: AnalysisConfig, contact_time_s: float,
                    impact_speed_mps: float, k_n_per_m: float, c_ns_per_m: float,
                    **kwargs) -> Diagnosis:
    """The diagnosis of one record, as ``analyze`` and the diagnosis node both run it: the
    planar contact baseline for an oblique test (it identifies its own), else the 1D Kelvin
    baseline (k, c)."""
    from crash_pipeline.workflow.diagnose_planar import diagnose_planar, planar_reason

    if planar_reason(test) is not None:
        d = diagnose_planar(test, cfg, contact_time_s, impact_speed_mps, **kwargs)
    else:
        data = diagnosis_data_from_test(test, contact_time_s, impact_speed_mps,
                                        integration_cfc=cfg.integration_cfc,
                                        comparison_cfc=cfg.total_vehicle_cfc,
                                        event_window_s=cfg.event_window_s)
        d = diagnose_data(data, k_n_per_m, c_ns_per_m, test.test_id, **kwargs)
    d.corrected_kinematics = corrected_kinematics(test, cfg, contact_time_s, impact_speed_mps,
                                                  d.result)
    return d


def corrected_kinematics(test: CrashTest, cfg: AnalysisConfig, contact_time_s: float,
                         impact_speed_mps: float, res: dx.DiagnosisResult
                         ) -> dict[str, Any] | None:
    """The kinematics with the selected sensor effects removed from the record (None when no
    sensor effect was selected): same keys as ``kinematics``."""
    from crash_pipeline.core.effects.registry import ordered
    from crash_pipeline.core.frames import integrate_planar
    from crash_pipeline.core.kinematics import kinematics_summary
    from crash_pipeline.report.document import planar_section

    sensor = [e for e in ordered(res.selected) if e.is_sensor_effect]
    if not sensor:
        return None
    ax, ay, _ = cg_acceleration(test, cfg.integration_cfc)
    yaw = (cfc_filter(test.gyro("z"), test.sample_rate_hz, cfg.integration_cfc)
           if "z" in test.gyro_axes else None)
    t_rel = test.t_s - contact_time_s
    channels = {"x": ax.copy()} | ({"y": ay.copy()} if ay is not None else {})
    signals = fx.Signals(yaw, None)
    delay = 0.0
    for e in sensor:
        p = res.final.params[e.name]
        e.correct(channels, t_rel, p, signals)
        delay += e.contact_delay_s(p)
    contact = contact_time_s + delay
    v0 = impact_speed_mps
    k = integrate_kinematics(test.t_s, channels["x"], v0, contact)
    out = kinematics_summary(k, v0, contact)
    if yaw is not None and "y" in channels:
        pk = integrate_planar(test.t_s, channels["x"], channels["y"], yaw, v0,
                              test.params.impact_angle_deg, contact)
        t_c = test.t_s - contact
        i_end = int(np.flatnonzero((t_c >= 0.0) & (t_c <= cfg.event_window_s))[-1])
        out["planar"] = planar_section(pk, i_end, v0, test.params.impact_angle_deg,
                                       test.sample_rate_hz)
    out["corrected_for"] = [e.name for e in sensor]
    return out


def diagnose_data(data: dx.DiagnosisData, k_n_per_m: float, c_ns_per_m: float, test_id: str,
                  **kwargs) -> Diagnosis:
    """The diagnosis from its inputs (what the diagnosis node has from its streams)."""
    t0 = time.perf_counter()
    k = max(float(k_n_per_m), 1e-9)
    c = max(float(c_ns_per_m), 0.0)
    res = dx.diagnose(data, k, c, **kwargs)
    # before / after on the whole record's time base, event window as models.kelvin
    t_rel = data.t_s
    window = (t_rel >= 0.0) & (t_rel <= data.event_window_s)
    sl = (t_rel >= min(-0.03, t_rel[0])) & (t_rel <= data.event_window_s + 0.05)
    tt = t_rel[sl]
    yaw = data.yaw_rate_radps[sl] if data.yaw_rate_radps is not None else None
    fin = res.final

    def sim(kk, cc, eff):
        return fx.simulate(tt, data.mass_kg, data.v0_mps, kk, cc, eff, yaw_rate_radps=yaw)

    base_resp = sim(k, c, {})
    # nothing selected: the model stays the baseline (not the diagnosis' own Kelvin refit)
    fin_resp = sim(fin.k_n_per_m, fin.c_ns_per_m, fin.params) if res.selected else base_resp
    w = window[sl]
    ax60, vel, crush = data.accel_mps2[sl], data.velocity_mps[sl], data.crush_m[sl]
    fs, cfc = data.sample_rate_hz, data.comparison_cfc
    before_u = _compare(fs, cfc, w, base_resp, ax60, vel, crush, False)
    after_u = _compare(fs, cfc, w, fin_resp, ax60, vel, crush, False)
    before = _compare(fs, cfc, w, base_resp, ax60, vel, crush, True)
    after = _compare(fs, cfc, w, fin_resp, ax60, vel, crush, True)
    if res.selected and not after.rmse_accel_g < before.rmse_accel_g:
        def domain_accel(f: dx.CandidateFit) -> np.ndarray:
            r = fx.simulate(res.t_domain_s, data.mass_kg, data.v0_mps, f.k_n_per_m,
                            f.c_ns_per_m, f.params,
                            yaw_rate_radps=_on(res.t_domain_s, data.t_s, data.yaw_rate_radps))
            return cfc_filter(r.accel_mps2, fs, cfc)

        fin_resp, after, after_u = withdraw(
            res, (base_resp, before, before_u), after.rmse_accel_g,
            lambda f: sim(f.k_n_per_m, f.c_ns_per_m, f.params),
            lambda r, filtered: _compare(fs, cfc, w, r, ax60, vel, crush, filtered),
            domain_accel)
    expl = dx.explain(res, _metrics(before), _metrics(after))
    res.explanation = expl
    return Diagnosis(test_id=test_id, result=res, before=before, after=after,
                     before_unfiltered=before_u, after_unfiltered=after_u, t_event_s=tt,
                     baseline_response=base_resp, final_response=fin_resp,
                     data_accel_cfc60_mps2=ax60, data_velocity_mps=vel, data_crush_m=crush,
                     explanation=expl, wall_time_s=time.perf_counter() - t0,
                     sample_rate_hz=fs, comparison_cfc=cfc)


def withdraw(res: dx.DiagnosisResult, baseline: tuple[Any, Comparison, Comparison],
             after_g: float, simulate: Callable[[dx.CandidateFit], Any],
             compare: Callable[[Any, bool], Comparison],
             domain_accel: Callable[[dx.CandidateFit], np.ndarray]
             ) -> tuple[Any, Comparison, Comparison]:
    """Never report a selection that fits the event window worse than the baseline: withdraw
    it, but keep what acts outside the contact (a drag, fitted alone) when that alone fits the
    window better (it describes the car after the crash, not the crash). ``baseline``: the
    baseline's (response, filtered, unfiltered comparison); ``simulate`` / ``compare`` /
    ``domain_accel``: the baseline's own (response of a fit, its comparison, its filtered
    acceleration on the fit domain). Returns the final (response, filtered, unfiltered)."""
    base_resp, before, before_u = baseline
    env = tuple(e for e in res.selected if fx.effect(e).kind == ENVIRONMENT)
    alone = next((f for f in res.candidates if env and f.effects == env and not f.context),
                 None)
    res.caveats.append(f"The extended model ({' + '.join(res.selected)}) fitted the event "
                       f"window worse than the baseline (acceleration RMSE "
                       f"{before.rmse_accel_g:.3f} -> {after_g:.3f} g): nothing is selected.")
    res.final.checks.append("fits the event window worse than the baseline: withdrawn")
    res.selected = ()
    res.final = res.baseline_refit
    res.final_accel_mps2 = res.baseline_accel_mps2
    if alone is not None:
        resp = simulate(alone)
        kept = compare(resp, True)
        if kept.rmse_accel_g < before.rmse_accel_g:
            res.caveats.append(f"{' + '.join(alone.effects)} alone does not fit the event "
                               "window worse than the baseline: it is kept.")
            res.selected = alone.effects
            res.final = alone
            res.final_accel_mps2 = domain_accel(alone)
            return resp, kept, compare(resp, False)
    return base_resp, before, before_u


def _on(t_new: np.ndarray, t: np.ndarray, y: np.ndarray | None) -> np.ndarray | None:
    """``y`` (on ``t``) at the samples ``t_new`` of the same time base, or None."""
    if y is None:
        return None
    return np.asarray(y)[np.searchsorted(t, t_new)]


def _metrics(c: Comparison) -> dict[str, float]:
    return {"rmse_accel_g": float(c.rmse_accel_g), "rmse_vel_mps": float(c.rmse_vel_mps),
            "rmse_disp_m": float(c.rmse_disp_m), "iso18571": float(c.iso18571)}


def _f(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def _cand(f: dx.CandidateFit) -> dict[str, Any]:
    return {
        "name": f.name,
        "evidence": dx.evidence(f),
        "delta_ic": _f(f.delta_ic),
        "delta_chi2_eff": _f(f.delta_chi2_eff),
        "extra_params": f.n_params - 2,
        "plausible": bool(f.plausible),
        "checks": list(f.checks),
        "params": {"k_n_per_m": float(f.k_n_per_m), "c_ns_per_m": float(f.c_ns_per_m),
                   **{f"{e}.{k}": float(v) for e, p in f.params.items() for k, v in p.items()}},
        "standard_errors": {k: _f(v) for k, v in f.standard_errors.items()},
        "effect_size_sigma": _f(f.effect_rms_sigma),
        "rms_accel_cfc60_g": _f(f.rms_accel_g),
        "fit_wall_time_s": float(f.wall_time_s),
        "n_function_evals": int(f.nfev),
    }


def diagnosis_report(d: Diagnosis) -> dict[str, Any]:
    """The ``diagnosis`` section of report.json (documented keys first, then extras)."""
    r = d.result
    out: dict[str, Any] = {
        "baseline": r.baseline,
        "mismatch": [{"channel": m.channel, "t_start_s": float(m.t_start_s),
                      "t_end_s": float(m.t_end_s), "note": m.note, "kind": m.kind,
                      "peak_sigma": _f(m.peak_sigma), "mean_residual_g": _f(m.mean_residual_g)}
                     for m in r.mismatch],
        "effects": [_cand(f) for f in r.candidates],
        "selected": list(r.selected),
        "before": _metrics(d.before),
        "after": _metrics(d.after),
        "explanation": d.explanation,
    }
    if d.corrected_kinematics is not None:
        out["corrected_kinematics"] = d.corrected_kinematics
    out["not_candidates"] = dict(r.not_candidates)
    out["combinations"] = [_cand(f) for f in r.combinations]
    out["final_model"] = _cand(r.final) | {"holdout": dict(r.final.holdout)}
    out["baseline_refit"] = _cand(r.baseline_refit)
    out["metrics_definition"] = (
        "core.metrics.compare on the event window (0 .. event_window_s from contact): model "
        "acceleration filtered with the same CFC 60 as the record (like-for-like; SAE J211 "
        "total-vehicle class), velocity and crush from the CFC 180 integration. "
        "before_unfiltered_model/after_unfiltered_model: the raw model, as models.kelvin")
    out["before_unfiltered_model"] = _metrics(d.before_unfiltered)
    out["after_unfiltered_model"] = _metrics(d.after_unfiltered)
    out["noise"] = {"sigma_rest_mps2": r.noise.sigma_rest_mps2,
                    "sigma_crash_median_mps2": _f(r.noise.sigma_crash_median_mps2),
                    "correlation_samples": r.noise.corr_samples, "n_eff": r.noise.n_eff,
                    "method": r.noise.method}
    out["information_criterion"] = ("BIC difference vs the Kelvin refit: Delta chi2_eff - "
                                    "Delta p ln(n_eff); selected when > "
                                    f"{r.settings['ic_threshold']:g} and plausible")
    out["sindy_residual_force"] = dict(r.sindy)
    out["settings"] = dict(r.settings)
    out["wall_time_s"] = float(d.wall_time_s)
    return out


def diagnosis_plot_data(d: Diagnosis) -> dict[str, Any]:
    """Arrays for the plots (times from contact, accelerations in g).

    ``residual``: the record minus the (CFC 60-filtered) baseline and final models over the fit
    domain with the noise level and the mismatch windows; ``event``: data (CFC 60), baseline
    and extended model accelerations (raw and CFC 60-filtered), velocities and crush from 30 ms
    before contact to 50 ms past the event window.
    """
    r = d.result
    fs, cfc = d.sample_rate_hz, d.comparison_cfc
    return {
        "residual": {
            "t_s": r.t_domain_s,
            "baseline_g": (r.data_accel_mps2 - r.baseline_accel_mps2) / G,
            "final_g": (r.data_accel_mps2 - r.final_accel_mps2) / G,
            "noise_sigma_g": r.noise.sigma_mps2 / G,
            "windows": [(m.t_start_s, m.t_end_s, m.kind, m.channel) for m in r.mismatch],
        },
        "event": {
            "t_s": d.t_event_s,
            "data_accel_g": d.data_accel_cfc60_mps2 / G,
            "baseline_accel_g": d.baseline_response.accel_mps2 / G,
            "final_accel_g": d.final_response.accel_mps2 / G,
            "baseline_accel_cfc60_g": cfc_filter(d.baseline_response.accel_mps2, fs, cfc) / G,
            "final_accel_cfc60_g": cfc_filter(d.final_response.accel_mps2, fs, cfc) / G,
            "data_velocity_mps": d.data_velocity_mps,
            "baseline_velocity_mps": d.baseline_response.velocity_meas_mps,
            "final_velocity_mps": d.final_response.velocity_meas_mps,
            "data_crush_m": d.data_crush_m,
            "baseline_crush_m": d.baseline_response.crush_meas_m,
            "final_crush_m": d.final_response.crush_meas_m,
            "final_label": r.final.name,
        },
    }
