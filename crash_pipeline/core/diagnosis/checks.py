"""Plausibility of a fitted candidate: convergence, bounds, determinacy, size, physics."""

from __future__ import annotations

import math

import numpy as np
from scipy.ndimage import minimum_filter1d, uniform_filter1d

from crash_pipeline.core import effects as fx
from crash_pipeline.core.diagnosis.data import CandidateFit, Noise
from crash_pipeline.core.diagnosis.fitting import is_log, test_scale
from crash_pipeline.core.diagnosis.problem import FitProblem
from crash_pipeline.core.effects.base import REST_MARGIN_S
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G


def switched_off(fit: CandidateFit, name: str) -> dict[str, dict[str, float]]:
    """The fitted model with effect ``name`` switched off (its neutral values)."""
    return {n: dict(v) for n, v in fit.params.items() if n != name}


def with_and_without(p: FitProblem, fit: CandidateFit, name: str
                     ) -> tuple[np.ndarray, np.ndarray]:
    """``fit``'s filtered model, and the same with effect ``name`` switched off."""
    return (p.model60(fit.k_n_per_m, fit.c_ns_per_m, fit.params),
            p.model60(fit.k_n_per_m, fit.c_ns_per_m, switched_off(fit, name)))


def contribution_sigma(p: FitProblem, noise: Noise, m_on: np.ndarray, m_off: np.ndarray
                       ) -> float:
    """What separates ``m_on`` from ``m_off``, in effective noise units over the objective."""
    d = ((m_on - m_off) / noise.sigma_mps2)[p.idx]
    return float(np.sqrt(np.sum(d * d) / noise.corr_samples))


#: effective chi^2 (3 sigma of one) that a sensor effect must gain where the car is free of
#: the barrier, and may not lose in the rest before contact
REST_EVIDENCE = 9.0
#: free of the barrier: resultant CFC 60 acceleration of the record below this (5 ms mean)
FREE_G = 0.3


def free_of_contact(p: FitProblem) -> np.ndarray:
    """Decimated objective samples (``p.idx``) where no contact force acts: before contact
    (clear of the filter's reach) and after it where the record's resultant stays below
    ``FREE_G``, on every channel of the problem."""
    n = p.t.size
    rows = np.reshape(p.a60, (-1, n))
    w = max(1, int(round(0.005 * p.fs)))
    mag = np.sqrt(sum(uniform_filter1d(a, w, mode="nearest") ** 2 for a in rows))
    # clear of the nearest pulse by 5 ms
    quiet = minimum_filter1d((mag < FREE_G * G).astype(np.int8), 2 * w + 1,
                             mode="nearest").astype(bool)
    free = (p.t < -REST_MARGIN_S) | ((p.t > 0.0) & quiet)
    return np.tile(free, rows.shape[0])[p.idx]


def rest_gain(p: FitProblem, noise: Noise, m_on: np.ndarray, m_off: np.ndarray,
              where: np.ndarray) -> float:
    """Effective chi^2 the model with an effect (``m_on``) gains over the model without it
    (``m_off``) on the decimated samples ``where`` (negative: it fits them worse)."""
    if not np.any(where):
        return 0.0
    r_on = ((p.a60 - m_on) / noise.sigma_mps2)[p.idx][where]
    r_off = ((p.a60 - m_off) / noise.sigma_mps2)[p.idx][where]
    return float(r_off @ r_off - r_on @ r_on) / noise.corr_samples


def check(p: FitProblem, noise: Noise, fit: CandidateFit, base: CandidateFit,
          min_effect_sigma: float) -> None:
    """Plausibility: convergence, bounds, determinacy, effect size, effect physics."""
    data = p.data
    checks: list[str] = []
    unresolved: list[str] = []
    rejected: list[str] = []
    ok = True
    absent = False
    if not fit.success:
        checks.append("least_squares stopped at its evaluation limit (not fully converged)")
    sc = test_scale(data, base.k_n_per_m, base.c_ns_per_m, p.baseline)
    for nm in fit.effects:
        effect = fx.effect(nm)
        eff_ok = True
        presence = effect.presence
        specs = effect.specs(sc)
        vals = fit.params[nm]
        present, determined = [], []
        for s in specs:
            if s.name not in presence:
                continue
            v = vals[s.name]
            if is_log(s) and s.neutral > 0.0:
                at_neutral = abs(math.log(v / s.neutral)) < 0.05
            else:
                at_neutral = abs(v - s.neutral) < 0.01 * (s.scale or (s.upper - s.lower))
            if at_neutral:
                continue
            present.append(s.name)
            se = fit.standard_errors.get(f"{nm}.{s.name}", math.inf)
            dist = abs(v - s.neutral)
            if se < dist:
                determined.append(s.name)
            if se > 0.5 * dist:
                checks.append(f"{nm}.{s.name} poorly determined (SE {se:.3g} vs {dist:.3g} "
                              "from neutral)")
        bound = [b for b in fit.at_bound if b.startswith(nm + ".")
                 and b.split(".", 1)[1] in presence]
        if bound:
            checks.append(f"{', '.join(bound)} at the plausibility bound: not physical")
            eff_ok = False
        if presence and not present:
            absent = True
            checks.append(f"{nm}: parameters at their neutral values: effect absent")
            unresolved.append(nm)
            eff_ok = False
        elif presence and not determined:
            checks.append(f"{nm}: no parameter determined (SE > distance from neutral): "
                          "not identifiable from this record")
            unresolved.append(nm)
            eff_ok = False
        for message, fatal in effect.physics_checks(vals, sc):
            checks.append(message)
            eff_ok = eff_ok and not fatal
        errors = {k.split(".", 1)[1]: v for k, v in fit.standard_errors.items()
                  if k.startswith(nm + ".")}
        if eff_ok and (why := effect.tolerance_check(vals, errors)) is not None:
            checks.append(why)
            eff_ok = False
        # the effect's own contribution, in noise units
        m_on, m_off = with_and_without(p, fit, nm)
        size = contribution_sigma(p, noise, m_on, m_off)
        fit.effect_rms_sigma = size if len(fit.effects) == 1 else min(
            size, fit.effect_rms_sigma if math.isfinite(fit.effect_rms_sigma) else size)
        floor = effect.min_contribution_mps2(p.baseline)
        if floor > 0.0:
            d = (m_on - m_off)[p.event]
            moved = float(np.sqrt(np.mean(d * d)))
            if moved < floor:
                checks.append(f"{nm}: moves the acceleration by {moved:.2f} m/s^2 RMS in the "
                              f"crash, under the {floor:g} that the model's own discrepancy "
                              "reads as: not a finding")
                eff_ok = False
        if size < min_effect_sigma:
            checks.append(f"{nm}: contribution only {size:.1f} sigma (effective): too small")
            if nm not in unresolved:
                unresolved.append(nm)
            eff_ok = False
        if effect.is_sensor_effect:
            before = rest_gain(p, noise, m_on, m_off, p.t_fit < -REST_MARGIN_S)
            if before < -REST_EVIDENCE:
                checks.append(f"{nm}: the rest before contact contradicts it (chi2_eff "
                              f"+{-before:.1f} there): a sensor error shows in the rest too")
                eff_ok = False
            # on top of a drag: the drag alone, which the effect's own fit may have bent
            m_ref = p.model60(base.k_n_per_m, base.c_ns_per_m, base.params) \
                if effect.shows_at_rest and base.effects else None
            if m_ref is not None:
                # an offset reads the same before contact, in the crash and after; fitted on
                # top of a drag, a drag before contact grown to cancel it can hide that the
                # approach does not show it: there it must fit better than the drag alone
                gain = rest_gain(p, noise, m_on, m_ref, p.t_fit < -REST_MARGIN_S)
                if gain < 0.0:
                    checks.append(f"{nm}: the rest before contact does not show it (chi2_eff "
                                  f"{gain:+.1f} there against the drag alone): a drag before "
                                  "contact cancels it")
                    eff_ok = False
            if effect.shows_at_rest:
                free = free_of_contact(p)
                gain = rest_gain(p, noise, m_on, m_off, free)
                if m_ref is not None:
                    # and against the drag alone: switched off, the effect leaves the drag
                    # its own fit bent, which explains the free phases worse than the drag did
                    gain = min(gain, rest_gain(p, noise, m_on, m_ref, free))
                if gain < REST_EVIDENCE:
                    checks.append(f"{nm}: where the car is free of the barrier it explains "
                                  f"only {gain:.1f} of chi2_eff (needs {REST_EVIDENCE:g}): "
                                  "there, no contact force can take its place")
                    eff_ok = False
        if not eff_ok:
            rejected.append(nm)
            ok = False
    if base.k_n_per_m > 0.0 and not (0.05 * base.k_n_per_m < fit.k_n_per_m
                                     < 19.0 * base.k_n_per_m):
        checks.append("base stiffness at its bound")
        ok = False
    fit.plausible = ok
    # present and above the noise, whatever check it fails: the record can be read as this
    # physics, so a sensor error is not the only reading (select._first_choice)
    fit.explains_record = ok or (not absent and fit.effect_rms_sigma >= min_effect_sigma)
    fit.checks = checks
    fit.unresolved = unresolved
    fit.rejected = rejected


