"""The plain-language account of a diagnosis."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.ndimage import uniform_filter1d

from crash_pipeline.core import effects as fx
from crash_pipeline.core.diagnosis.data import CandidateFit, DiagnosisResult
from crash_pipeline.core.effects.base import ENVIRONMENT
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G


def describe_params(f: CandidateFit) -> str:
    parts = [fx.effect(e).describe(f.params[e]) for e in f.effects]
    return "; ".join(parts)


def evidence(f: CandidateFit) -> str:
    """One line: how much the candidate explains against its cost, and its checks."""
    if not f.effects:
        return "baseline"
    s = (f"Delta IC = {f.delta_ic:.1f} (Delta chi2_eff = {f.delta_chi2_eff:.1f} for "
         f"{f.n_params - 2} extra parameter{'s' if f.n_params > 3 else ''}); event-window RMS "
         f"residual {f.rms_accel_g:.3f} g; {describe_params(f)}")
    if f.checks:
        s += "; checks: " + "; ".join(f.checks)
    return s


#: how the explanation names each baseline model and its contact element
_BASELINE_WORDS = {
    "kelvin": ("linear Kelvin model", "Kelvin element"),
    "planar_contact": ("planar contact model (rigid car, Kelvin elements at the struck front and "
                       "rear corners, frictionless rigid barrier)", "corner elements"),
}


def explain(res: DiagnosisResult, before: Mapping[str, float], after: Mapping[str, float]
            ) -> str:
    """The plain-language account: where, what physics, how modelled, gain, what remains."""
    parts = []
    model, element = _BASELINE_WORDS.get(res.baseline, (res.baseline, "baseline element"))
    if res.mismatch:
        where = "; ".join(f"{m.kind} {m.t_start_s * 1e3:.0f}-{m.t_end_s * 1e3:.0f} ms "
                          f"({m.channel})" for m in res.mismatch[:6])
        more = f" and {len(res.mismatch) - 6} more" if len(res.mismatch) > 6 else ""
        parts.append(f"The {model} (k = {res.baseline_k_n_per_m / 1e3:.0f} kN/m, "
                     f"c = {res.baseline_c_ns_per_m:.0f} N s/m) departs from the record beyond "
                     f"its noise ({res.noise.sigma_crash_median_mps2 / G:.3f} g in the crash, "
                     f"{res.noise.sigma_rest_mps2 / G:.4f} g at rest) at: {where}{more}.")
    else:
        parts.append(f"The {model} stays within the record's own noise "
                     f"({res.noise.sigma_crash_median_mps2 / G:.3f} g in the crash) everywhere.")
    if res.selected:
        f = res.final
        crash = [e for e in res.selected if fx.effect(e).kind != ENVIRONMENT]
        outside = [e for e in res.selected if fx.effect(e).kind == ENVIRONMENT]
        if crash:
            phys = " and ".join(fx.effect(e).physics for e in crash)
            parts.append(f"Missing physics: {phys}.")
        if outside:
            phys = " and ".join(fx.effect(e).physics for e in outside)
            parts.append(f"{'Beside that, o' if crash else 'O'}utside the crash itself: "
                         f"{phys}.")
        parts.append(f"Modelled as {' + '.join(res.selected)} on the {element} "
                     f"(k = {f.k_n_per_m / 1e3:.0f} kN/m, c = {f.c_ns_per_m:.0f} N s/m; "
                     f"{describe_params(f)}), identified by output error; it beats the "
                     f"baseline by Delta IC = {f.delta_ic:.0f}.")
        ratio = after["rmse_accel_g"] / before["rmse_accel_g"] if before["rmse_accel_g"] else 1
        parts.append(f"Fit: acceleration RMSE {before['rmse_accel_g']:.3f} -> "
                     f"{after['rmse_accel_g']:.3f} g ({ratio:.2f} x), velocity "
                     f"{before['rmse_vel_mps']:.3f} -> {after['rmse_vel_mps']:.3f} m/s, crush "
                     f"{before['rmse_disp_m'] * 100:.1f} -> {after['rmse_disp_m'] * 100:.1f} cm,"
                     f" ISO/TS 18571 {before['iso18571']:.3f} -> {after['iso18571']:.3f}.")
        runner = [c for c in res.candidates if c.effects[0] not in res.selected and c.plausible
                  and c.delta_ic > 0]
        if runner:
            parts.append(f"Also considered: {runner[0].name} (Delta IC {runner[0].delta_ic:.0f}"
                         ", not needed once the selection is in).")
        rival = _rival(res)
        if rival is not None:
            parts.append(f"Nearly as good: {rival.name} (Delta IC {rival.delta_ic:.1f}), a "
                         f"{'sensor' if fx.effect(rival.name).is_sensor_effect else 'vehicle'}"
                         " explanation of the same mismatch; the vehicle physics is preferred "
                         "unless the sensor effect is significantly better. Evidence outside "
                         "these channels (contact switch, film, mounting) decides.")
    else:
        best = res.candidates[0] if res.candidates else None
        thr = res.settings.get("ic_threshold", 5.0)
        if (best is not None and best.plausible and best.delta_ic > thr
                and fx.effect(best.name).is_sensor_effect):
            parts.append(f"{best.name} scores Delta IC = {best.delta_ic:.1f} but vehicle "
                         "physics explains nearly as much without reaching significance "
                         "itself: the record cannot tell a sensor fault from the car here, so "
                         "neither is named. The baseline is kept.")
        elif best is not None and best.fits_crash_worse:
            parts.append(f"{best.name} scores Delta IC = {best.delta_ic:.1f}, but it fits the "
                         "crash (the event window) worse than the baseline: its gain lies in "
                         "the rest phases, which cannot pay for a worse crash. Nothing else is "
                         "chosen; the baseline is kept.")
        elif best is not None:
            parts.append(f"No catalogue effect pays for its parameters: the best, {best.name}, "
                         f"scores Delta IC = {best.delta_ic:.1f} "
                         f"(threshold {res.settings['ic_threshold']:g})"
                         + ("" if best.plausible else " and fails its plausibility checks")
                         + ". The baseline is kept.")
    parts.append(remaining(res))
    parts += res.caveats
    for nm, why in res.not_candidates.items():
        parts.append(f"{nm}: {why}.")
    return " ".join(parts)


def _rival(res: DiagnosisResult) -> CandidateFit | None:
    """A sensor effect within the IC threshold of the first selected vehicle effect."""
    crash = [e for e in res.selected if fx.effect(e).kind != ENVIRONMENT]
    first = next((c for c in res.candidates if crash and c.effects and c.effects[0] == crash[0]),
                 None)
    if first is None or fx.effect(first.name).is_sensor_effect:
        return None
    thr = res.settings.get("ic_threshold", 5.0)
    return next((c for c in res.candidates if c.effects[0] not in res.selected and c.plausible
                 and fx.effect(c.name).is_sensor_effect
                 and c.delta_ic >= first.delta_ic - thr), None)


def remaining(res: DiagnosisResult) -> str:
    r = res.data_accel_mps2 - res.final_accel_mps2
    z = np.abs(uniform_filter1d(r, 20)) / res.noise.sigma_mps2
    frac = float(np.mean(z > 4.0))
    if frac < 0.01:
        return "What remains is at the noise level."
    return (f"What remains: {frac * 100:.0f} % of the domain still exceeds 4 sigma (largest "
            f"{np.max(np.abs(r)) / G:.2f} g), physics outside the catalogue or a second-order "
            "effect.")
