"""Locate, attribute and select: the diagnosis of one recording."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crash_pipeline.core import effects as fx
from crash_pipeline.core.cfc import cfc_filter
from crash_pipeline.core.diagnosis.checks import check, contribution_sigma, with_and_without
from crash_pipeline.core.diagnosis.data import CandidateFit, DiagnosisData, DiagnosisResult
from crash_pipeline.core.diagnosis.fitting import (
    event_rms_g,
    fit_candidate,
    information_criterion,
    k_ref,
    test_scale,
)
from crash_pipeline.core.diagnosis.holdout import holdout_check
from crash_pipeline.core.diagnosis.planar import PlanarDiagnosisData, PlanarFitProblem
from crash_pipeline.core.diagnosis.problem import FitProblem
from crash_pipeline.core.effects.base import ENVIRONMENT, MIN_REST_S, REST_MARGIN_S
from crash_pipeline.errors import CrashInputError


def _preferred(fits: list[CandidateFit], ic_threshold: float,
               added: Callable[[CandidateFit], str],
               joint: Callable[[CandidateFit, CandidateFit], CandidateFit] | None = None,
               eligible: Callable[[CandidateFit], bool] = lambda f: True
               ) -> CandidateFit | None:
    """The best significant fit of ``fits`` (plausible ones, best first), except that vehicle
    physics goes before a sensor effect that is better by less than the IC threshold. When
    that vehicle physics is not significant itself, nothing is: the record cannot tell the
    two apart. A soft crush onset and a late clock look alike on one pulse; blaming the
    sensor needs significant evidence (docs/method.md, Select): the sensor effect goes first
    only when, fitted together with its look-alike (``joint``), it stays determined and the
    look-alike does not. ``eligible``: what may be chosen (the rivals that keep a sensor
    effect from going first are all of ``fits``; one that may not be chosen leaves nothing)."""
    top = next((f for f in fits if f.delta_ic > ic_threshold and eligible(f)), None)
    if top is None or not fx.effect(added(top)).is_sensor_effect:
        return top
    alikes = fx.effect(added(top)).look_alikes(top.params[added(top)])
    alike = next((f for f in fits if added(f) in alikes and f.delta_ic > ic_threshold), None)
    if alike is not None:
        if joint is not None and top.delta_ic > alike.delta_ic:
            both = joint(top, alike)
            if added(alike) in both.unresolved and added(top) not in both.unresolved:
                return top
        return alike if eligible(alike) else None
    physical = next((f for f in fits if not fx.effect(added(f)).is_sensor_effect), None)
    if physical is not None and physical.delta_ic >= top.delta_ic - ic_threshold:
        return physical if physical.delta_ic > ic_threshold and eligible(physical) else None
    return top


def _first_choice(singles: list[CandidateFit], ic_threshold: float,
                  joint: Callable[[CandidateFit, CandidateFit], CandidateFit] | None = None,
                  together: Callable[[CandidateFit, CandidateFit], CandidateFit] | None = None,
                  closer: Callable[[CandidateFit], bool] = lambda f: True
                  ) -> CandidateFit | None:
    """The first effect of the selection: the preferred significant plausible single.

    A sensor effect is not blamed while vehicle physics explains the record as well, even
    physics whose fit fails a check (``explains_record``): the car can then be read into the
    record, and blaming the sensor for it is the worse error. Nor is it blamed when, fitted
    ``together`` with the best significant plausible vehicle physics, it fails its own checks
    (a clock offset that shrinks into its tolerance): the error is then in the model's car,
    not in the sensor, and that vehicle physics goes first. Only a single that fits the event
    no worse than the model it extends (``closer``) is chosen, as for every later addition: a
    gain in the rest phases cannot pay for a worse crash."""
    top = _preferred([f for f in singles if f.plausible], ic_threshold,
                     lambda f: f.effects[0], joint, closer)
    if top is None or not fx.effect(top.effects[0]).is_sensor_effect:
        return top
    rival = next((f for f in singles if not fx.effect(f.effects[0]).is_sensor_effect
                  and f.explains_record and not f.plausible
                  and f.delta_ic >= top.delta_ic - ic_threshold), None)
    if rival is not None:
        return None
    # (judged on the same reference: a sensor effect judged without the drag is not refitted
    # next to physics judged on top of it)
    vehicle = next((f for f in singles if not fx.effect(f.effects[0]).is_sensor_effect
                    and f.plausible and f.delta_ic > ic_threshold
                    and f.context == top.context and closer(f)), None)
    if together is not None and vehicle is not None \
            and top.effects[0] in together(top, vehicle).rejected:
        return vehicle
    return top


@dataclass
class _Judged:
    """One single-effect fit of :func:`diagnose`, as a task that can travel to a worker."""

    p: FitProblem | PlanarFitProblem
    noise: Any
    name: str
    ref: CandidateFit
    context: tuple[str, ...]
    base: CandidateFit
    on_drag: bool
    scale: Any
    ring: float
    min_effect_sigma: float


def _single_fit(p: FitProblem | PlanarFitProblem, noise: Any, nm: str, ref: CandidateFit,
                context: tuple[str, ...], scale: Any, ring: float, min_effect_sigma: float
                ) -> tuple[CandidateFit, int]:
    """Effect ``nm`` fitted on top of ``ref`` (its ``context`` carried), judged; and the
    simulations it took. Runs on a shallow copy of ``p``: the same in this process or in a
    worker, so that a parallel diagnosis counts and computes exactly as a serial one."""
    p = copy.copy(p)
    p.n_sims = 0
    effect = fx.effect(nm)
    carried = {s: v for e in context for s, v in ref.params[e].items()}
    starts = [carried | st for st in (effect.starts(scale, ring) or [{}])]
    # vehicle physics has the benefit of the doubt: its starts are screened with the
    # element following them, a sensor effect's at the reference unless nothing in the
    # car looks like it there (docs/decisions.md)
    groups: dict[tuple, list[dict[str, float]]] = {}
    for st in starts:
        key = (effect.screen_with_element(st), tuple(sorted(effect.start_limits(st).items())))
        groups.setdefault(key, []).append(st)
    f = min((fit_candidate(p, noise, (nm,), ref.k_n_per_m, ref.c_ns_per_m, starts=group,
                           max_nfev=effect.max_nfev, context=context,
                           refit_screen=screened, limits=dict(limits),
                           screen_grid=effect.is_sensor_effect)
             for (screened, limits), group in groups.items()), key=lambda g: g.chi2)
    information_criterion(f, ref, noise)
    check(p, noise, f, ref, min_effect_sigma)
    f.rms_accel_g = event_rms_g(p, p.model60(f.k_n_per_m, f.c_ns_per_m, f.params))
    return f, p.n_sims


def _rest_before_contact_s(p: FitProblem | PlanarFitProblem) -> float:
    """How much of the record lies before contact, clear of the filter's reach of the pulse."""
    return max(0.0, -REST_MARGIN_S - float(p.t[0])) if p.t.size else 0.0


def _judged_fit(task: _Judged) -> tuple[CandidateFit, int]:
    """A crash-phase single, on top of the drag when one was found (``task.on_drag``)."""
    t = task
    f, n = _single_fit(t.p, t.noise, t.name, t.ref, t.context, t.scale, t.ring,
                       t.min_effect_sigma)
    rest = _rest_before_contact_s(t.p) >= MIN_REST_S
    if t.on_drag and fx.effect(t.name).shows_at_rest and rest and all(
            contribution_sigma(t.p, t.noise, *with_and_without(t.p, f, e)) < t.min_effect_sigma
            for e in t.context):
        # a sensor offset and a drag before contact read alike in the rest before it:
        # when, on top of the drag, the offset takes the drag's place (the drag adds less
        # than the noise there), the offset is judged without the drag too. Not when the
        # record has no such rest: an offset along the heading and a drag after the crash
        # then read alike everywhere, and the drag, found first, stays
        alone, n_alone = _single_fit(t.p, t.noise, t.name, t.base, (), t.scale, t.ring,
                                     t.min_effect_sigma)
        n += n_alone
        # (on a drag, ``ref`` is the drag's fit: its IC gain over the baseline)
        if alone.plausible and alone.delta_ic > f.delta_ic + t.ref.delta_ic:
            return alone, n
    return f, n


def diagnose(data: DiagnosisData | PlanarDiagnosisData, k_n_per_m: float, c_ns_per_m: float,
             *, candidates: Sequence[str] | None = None, ic_threshold: float = 5.0,
             min_effect_sigma: float = 3.0, z_locate: float = 4.0, domain_end_s: float = 0.4,
             pre_s: float = 0.2, fit_rate_hz: float = 2000.0, max_effects: int = 3,
             holdout: bool = True, min_yaw_rate_radps: float = 0.02, max_joint: int = 3,
             max_masked: int = 3, min_share: float | None = None,
             map_fn: Callable[..., Iterable[Any]] = map) -> DiagnosisResult:
    """Locate, attribute, select and explain (docs/method.md) for one recording.

    ``data``: a :class:`DiagnosisData` (1D Kelvin baseline) or a
    :class:`~.planar.PlanarDiagnosisData` (planar contact baseline); ``candidates``: the
    effects to try (default: every catalogue effect that extends that baseline).
    ``map_fn(fn, tasks)``: how the independent single-effect fits are run (default the
    builtin ``map``, here; a process pool's map runs them in parallel with the same result).
    """
    t0 = time.perf_counter()
    k0, c0 = float(k_n_per_m), float(c_ns_per_m)
    if not (k0 > 0.0 and c0 >= 0.0):
        raise CrashInputError("diagnosis", f"baseline k = {k0:g}, c = {c0:g} is not a Kelvin "
                                           "element")
    p: FitProblem | PlanarFitProblem = (
        PlanarFitProblem(data, domain_end_s, pre_s, fit_rate_hz)
        if isinstance(data, PlanarDiagnosisData) else
        FitProblem(data, domain_end_s, pre_s, fit_rate_hz))
    if candidates is None:
        candidates = fx.names_for(p.baseline)
    if min_share is None:
        min_share = p.min_share
    base_resp = p.simulate(k0, c0, {})
    b60 = p.filtered(base_resp.accel_mps2)
    b180 = (np.concatenate([cfc_filter(part, p.fs, 180) for part in
                            np.split(base_resp.accel_mps2, len(b60) // p.t.size)]))
    noise = p.estimate_noise(b60, b180)
    p.w = 1.0 / noise.sigma_mps2
    mismatch = p.locate(b60, noise.sigma_mps2, z_locate) + p.extra_mismatch(base_resp)
    mismatch.sort(key=lambda m: m.t_start_s)

    not_cand: dict[str, str] = {}
    cands = []
    for nm in candidates:
        why = fx.effect(nm).unavailable(p.t, p.signals, min_yaw_rate_radps)
        if why is not None:
            not_cand[nm] = why
            continue
        cands.append(nm)

    base = fit_candidate(p, noise, (), k0, c0)
    ring = p.ringing_hz(b60)
    scale = test_scale(data, k0, c0, p.baseline)
    base.rms_accel_g = event_rms_g(p, p.model60(base.k_n_per_m, base.c_ns_per_m, {}))
    base.delta_ic = 0.0

    def single(nm: str, ref: CandidateFit, context: tuple[str, ...]) -> CandidateFit:
        f, n_sims = _single_fit(p, noise, nm, ref, context, scale, ring, min_effect_sigma)
        p.n_sims += n_sims
        return f

    def ranked(fits: list[CandidateFit]) -> list[CandidateFit]:
        return sorted(fits, key=lambda f: (not (f.plausible and f.delta_ic > 0.0), -f.delta_ic))

    # What acts outside the contact (a drag) is decided first, against the baseline; when it
    # is there, the crash-phase effects are attributed on top of it, so that it can neither
    # pass for one of them nor hide one (it is reported next to them, not instead).
    outside = ranked([single(nm, base, ()) for nm in cands
                      if fx.effect(nm).kind == ENVIRONMENT])
    ref, context = base, ()
    env = next((f for f in outside if f.plausible and f.delta_ic > ic_threshold), None)
    if env is not None:
        ref, context = env, env.effects

    # the singles are independent of each other: ``map_fn`` may fit them in parallel
    tasks = [_Judged(p, noise, nm, ref, context, base, env is not None, scale, ring,
                     min_effect_sigma) for nm in cands if fx.effect(nm).kind != ENVIRONMENT]
    judged = list(map_fn(_judged_fit, tasks))
    p.n_sims += sum(n for _, n in judged)
    singles = ranked([f for f, _ in judged])

    selected: list[str] = []
    current = ref
    combos: list[CandidateFit] = []
    fits_by_set: dict[frozenset, CandidateFit] = {frozenset(): ref}
    for f in singles:
        fits_by_set[frozenset(f.effects)] = f

    def combination(names: tuple[str, ...], start_from: CandidateFit) -> CandidateFit:
        """The joint fit of ``names`` (once per set), from the singles' parameters and the
        element of ``start_from``."""
        if (got := fits_by_set.get(frozenset(names))) is not None:
            return got
        start = {s: v for e in context for s, v in ref.params[e].items()}
        for e in names:
            start.update(fits_by_set[frozenset((e,))].params.get(e, {}))
        j = fit_candidate(p, noise, names, start_from.k_n_per_m, start_from.c_ns_per_m,
                          starts=[start], max_nfev=40, context=context)
        information_criterion(j, ref, noise)
        check(p, noise, j, ref, min_effect_sigma)
        j.rms_accel_g = event_rms_g(p, p.model60(j.k_n_per_m, j.c_ns_per_m, j.params))
        combos.append(j)
        fits_by_set[frozenset(names)] = j
        return j

    def joint(a: CandidateFit, b: CandidateFit) -> CandidateFit:
        return combination(a.effects + b.effects, a)

    # the final model is compared with the baseline itself (workflow.diagnose): the first
    # choice is one that fits the event no worse than it, nor than the refit it extends;
    # failing any, one no worse than that refit (later additions may still bring it below)
    baseline_rms_g = event_rms_g(p, b60)

    def extended(f: CandidateFit) -> CandidateFit:
        return ref if f.context == context else base

    def bar_g(f: CandidateFit) -> float:
        return min(baseline_rms_g, extended(f).rms_accel_g)

    def closer(f: CandidateFit) -> bool:
        return f.rms_accel_g <= bar_g(f)

    def closer_than_extended(f: CandidateFit) -> bool:
        return f.rms_accel_g <= extended(f).rms_accel_g

    judge = joint if p.contact_instant_continuous else None
    first = (_first_choice(singles, ic_threshold, judge, joint, closer)
             or _first_choice(singles, ic_threshold, judge, joint, closer_than_extended))
    for f in singles:
        if f is not first and f.plausible and f.delta_ic > ic_threshold and not closer(f):
            f.fits_crash_worse = True
            f.checks.append(f"fits the event window worse than the baseline or the fit it "
                            f"extends ({f.rms_accel_g:.3f} g against "
                            f"{bar_g(f):.3f} g): not "
                            "chosen first")
    if first is not None:
        if first.context != context:   # judged without the drag: the rest goes without it
            ref, context = base, ()
        selected = [first.effects[0]]
        current = first
        while len(selected) < max_effects:
            passing: list[CandidateFit] = []
            eligible = [f for f in singles if f.effects[0] not in selected and f.plausible
                        and f.delta_ic > ic_threshold]
            runners = eligible[:max_joint]
            if any(fx.effect(f.effects[0]).is_sensor_effect for f in runners):
                # a sensor effect is tried only next to the best vehicle physics left
                runners += [f for f in eligible[max_joint:]
                            if not fx.effect(f.effects[0]).is_sensor_effect][:1]
            # vehicle physics that the selection masks: a soft onset hides the sharp start a
            # rate damping gives, so alone it may explain nothing and together clearly more
            # (a single that ended worse than the model it extends did not converge: nested,
            # it cannot be worse at its optimum, and it is not tried again)
            masked = [f for f in singles if f.effects[0] not in selected and f not in eligible
                      and not fx.effect(f.effects[0]).is_sensor_effect][:max_masked]
            runners += [f for f in masked if f.delta_chi2_eff >= 0.0]
            for f in runners:
                nm = f.effects[0]
                names = tuple(selected) + (nm,)
                j = combination(names, current)
                gain = j.delta_ic - current.delta_ic
                # it must explain a real share of what the selection leaves above the noise
                excess = current.chi2_eff - noise.n_eff
                share = (current.chi2_eff - j.chi2_eff) / excess if excess > 0 else 0.0
                needed = all(j.delta_ic - fits_by_set.get(frozenset(set(names) - {e}), ref)
                             .delta_ic > ic_threshold for e in names
                             if frozenset(set(names) - {e}) in fits_by_set)
                # and it must not fit the event worse than the selection it extends (a gain
                # in the rest phases cannot pay for a worse crash)
                closer = j.rms_accel_g <= current.rms_accel_g
                if (j.plausible and gain > ic_threshold and needed and share >= min_share
                        and closer):
                    passing.append(j)
            # the same rule as for the first: vehicle physics before an equally good sensor
            best_add = _preferred(sorted(passing, key=lambda f: -f.delta_ic), ic_threshold,
                                  lambda f: f.effects[-1])
            if best_add is None:
                break
            selected = list(best_add.effects)
            current = best_add
    if env is not None:
        # both ICs against the plain baseline, so the report compares like with like
        for f in [*singles, *combos]:
            information_criterion(f, base, noise)
    selected = [*selected, *context]
    singles = ranked([*singles, *outside])
    final = current
    if selected and holdout:
        final.holdout = holdout_check(p, noise, final, base)
        if final.holdout["heldout_improvement"] <= 0.0:
            final.checks.append("held-out blocks do not confirm the improvement: dropped")
            selected, final = [], base
    # the crash-phase findings first, what acts outside the contact after them
    selected = sorted(selected, key=lambda e: fx.effect(e).kind == ENVIRONMENT)
    f60 = p.model60(final.k_n_per_m, final.c_ns_per_m, final.params)
    k_floor = k_ref(data, 0.0)
    sparse = (p.sparse_regression(base.k_n_per_m, base.c_ns_per_m) if k0 >= 0.01 * k_floor
              else {})
    res = DiagnosisResult(
        baseline_k_n_per_m=k0, baseline_c_ns_per_m=c0, noise=noise, mismatch=mismatch,
        baseline_refit=base, candidates=singles, combinations=combos,
        selected=tuple(selected), final=final, not_candidates=not_cand, sindy=sparse,
        explanation="", t_domain_s=p.t, data_accel_mps2=p.a60, baseline_accel_mps2=b60,
        final_accel_mps2=f60,
        settings={"ic_threshold": ic_threshold, "min_effect_sigma": min_effect_sigma,
                  "z_locate": z_locate, "min_share": min_share, "domain_end_s": domain_end_s,
                  "pre_s": pre_s,
                  "fit_rate_hz": fit_rate_hz, "n_simulations": float(p.n_sims)})
    res.caveats += p.caveats(k0, k_floor)
    res.baseline = p.baseline
    res.explanation = ""
    res.wall_time_s = time.perf_counter() - t0
    return res

