"""Output-error fit of the baseline extended by effects, and its information criterion."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence

import numpy as np
from scipy.optimize import least_squares

from crash_pipeline.core import effects as fx
from crash_pipeline.core.diagnosis.data import CandidateFit, DiagnosisData, Noise
from crash_pipeline.core.diagnosis.problem import FitProblem
from crash_pipeline.core.units import STANDARD_GRAVITY_MPS2 as G


def is_log(s: fx.ParamSpec) -> bool:
    return s.lower > 0.0 and s.upper / s.lower >= 50.0


def to_unit(s: fx.ParamSpec, v: float) -> float:
    v = min(max(v, s.lower), s.upper)
    if is_log(s):
        return math.log(v / s.lower) / math.log(s.upper / s.lower)
    return (v - s.lower) / (s.upper - s.lower)


def from_unit(s: fx.ParamSpec, q: float) -> float:
    if is_log(s):
        return s.lower * (s.upper / s.lower) ** q
    return s.lower + q * (s.upper - s.lower)


def k_ref(data: DiagnosisData, k0: float) -> float:
    """Stiffness scale for the effect bounds: the baseline's, or - when the baseline has
    (almost) no spring - the one a Kelvin pulse of the measured crush would need."""
    cm = max(data.max_crush_m, 1e-3)
    return max(k0, 0.1 * data.mass_kg * (data.v0_mps / cm) ** 2)


def test_scale(data: DiagnosisData, k0: float, c0: float, baseline: str = "kelvin"
               ) -> fx.TestScale:
    """The scale the effects' bounds and start values take from this test and baseline."""
    k = k_ref(data, k0)
    c = max(c0, 0.05 * 2.0 * math.sqrt(k * data.mass_kg))
    return fx.scale(k, c, data.mass_kg, data.v0_mps, data.max_crush_m, baseline)


def candidate_specs(names: Sequence[str], data: DiagnosisData, k0: float, c0: float,
                    baseline: str = "kelvin") -> list[tuple[str, fx.ParamSpec]]:
    """(effect name, parameter spec) of every extra parameter of the effects ``names``."""
    sc = test_scale(data, k0, c0, baseline)
    return [(nm, s) for nm in names for s in fx.effect(nm).specs(sc)]


def unpack(q: np.ndarray, specs, k0: float, c_ref: float, mass: float):
    k, c = float(q[0]) * k0, float(q[1]) * c_ref
    eff: dict[str, dict[str, float]] = {}
    for (nm, s), qi in zip(specs, q[2:], strict=True):
        eff.setdefault(nm, {})[s.name] = from_unit(s, float(qi))
    return k, c, {nm: fx.effect(nm).complete(p, mass) for nm, p in eff.items()}


#: the (k, c) factors a start screened with the element following tries first
SCREEN_K_FACTORS, SCREEN_C_FACTORS = (0.88, 1.0, 1.12), (0.8, 1.0, 1.2)


def fit_candidate(p: FitProblem, noise: Noise, names: Sequence[str], k0: float, c0: float, *,
                  starts: Sequence[Mapping[str, float]] | None = None, max_nfev: int = 60,
                  context: Sequence[str] = (), refit_screen: bool = False,
                  limits: Mapping[str, tuple[float, float]] | None = None,
                  screen_grid: bool = False) -> CandidateFit:
    """Fit the baseline element and the effects ``names`` (on top of ``context``) from
    ``starts``. ``refit_screen``: on a screened problem, each start's (k, c) first follows its
    effect values (a few evaluations) before the starts are compared: an effect that takes
    force away (a soft onset) fits worse than none at the reference (k, c) and far better
    once they follow it. ``limits``: narrower bounds
    (physical units) of parameters of ``names``, by parameter name. ``screen_grid``: the
    element of a start screened with it following tries a coarse (k, c) grid first."""
    t_start = time.perf_counter()
    data = p.data
    k_sc = k_ref(data, k0)
    c_ref = max(c0, 0.05 * 2.0 * math.sqrt(k_sc * data.mass_kg))
    specs = candidate_specs(tuple(context) + tuple(names), data, k0, c0, p.baseline)
    limits = limits or {}
    lo = np.array([0.05 * k0 / k_sc, 0.0] + [to_unit(s, limits[s.name][0])
                                             if nm in names and s.name in limits else 0.0
                                             for nm, s in specs])
    hi = np.array([20.0, 20.0] + [to_unit(s, limits[s.name][1])
                                  if nm in names and s.name in limits else 1.0
                                  for nm, s in specs])
    start_list = list(starts) if starts else [{}]

    def fun(q):
        k, c, eff = unpack(q, specs, k_sc, c_ref, data.mass_kg)
        return p.resid(p.model60(k, c, eff))

    def q_start(st: Mapping[str, float]) -> np.ndarray:
        # a start may also move the baseline element ("k_scale", "c_scale": factors)
        gk, gc = float(st.get("k_scale", 1.0)), float(st.get("c_scale", 1.0))
        q0 = np.array([gk * k0 / k_sc, gc * c0 / c_ref] + [to_unit(s, st.get(s.name, s.start))
                                                            for _, s in specs])
        return np.clip(q0, lo + 1e-9, hi - 1e-9)

    q_starts = [q_start(st) for st in start_list]
    nfev = 0
    if p.screen_starts and (len(q_starts) > 1 or (screen_grid and refit_screen)):
        # expensive models: optimise from the best start only (one simulation per start).
        # The effect at its neutral values (the reference model) is screened too, so that a
        # fit never ends worse than the model it extends when every start is far off.
        own = {s.name: s.neutral for nm, s in specs if nm in names}
        q_starts.append(q_start({**start_list[0], **own}))
        costs = []
        for i, q0 in enumerate(q_starts):
            if refit_screen and i < len(start_list):
                def kc(x, q0=q0):
                    return fun(np.concatenate([x, q0[2:]]))
                x0 = q0[:2]
                if screen_grid:
                    # the planar objective has cliffs in (k, c) (a tail slap that comes or
                    # goes) on which a local step from the reference can stall
                    grid = [np.clip(x0 * (gk, gc), lo[:2] + 1e-9, hi[:2] - 1e-9)
                            for gk in SCREEN_K_FACTORS for gc in SCREEN_C_FACTORS]
                    gcost = [float(r @ r) for r in map(kc, grid)]
                    nfev += len(grid)
                    x0 = grid[int(np.argmin(gcost))]
                short = least_squares(kc, x0, bounds=(lo[:2], hi[:2]), method="trf",
                                      x_scale="jac", diff_step=1e-4, max_nfev=6)
                nfev += short.nfev
                q_starts[i] = q0 = np.concatenate([short.x, q0[2:]])
                costs.append(2.0 * float(short.cost))
                continue
            r = fun(q0)
            costs.append(float(r @ r))
            nfev += 1
        q_starts = [q_starts[int(np.argmin(costs))]]
    max_nfev = min(max_nfev, p.max_nfev)
    best = None
    for q0 in q_starts:
        res = least_squares(fun, q0, bounds=(lo, hi), method="trf", x_scale="jac",
                            diff_step=1e-4, ftol=1e-6, xtol=1e-6, gtol=1e-8, max_nfev=max_nfev)
        nfev += res.nfev
        if best is None or res.cost < best.cost:
            best = res
    assert best is not None
    k, c, eff = unpack(best.x, specs, k_sc, c_ref, data.mass_kg)
    chi2 = 2.0 * float(best.cost)
    fit = CandidateFit(effects=tuple(names), k_n_per_m=k, c_ns_per_m=c, params=eff, chi2=chi2,
                       chi2_eff=chi2 / noise.corr_samples, n_params=2 + len(specs),
                       success=bool(best.status > 0), nfev=nfev, context=tuple(context))
    fit.at_bound = [f"{nm}.{s.name}" for (nm, s), qi in zip(specs, best.x[2:], strict=True)
                    if (qi > 0.995 and s.upper != s.neutral) or (qi < 0.005
                                                                  and s.lower != s.neutral)]
    # standard errors in physical units (chi2 units: cov = L (J^T J)^-1 in unit parameters)
    J = best.jac
    try:
        cov = noise.corr_samples * np.linalg.pinv(J.T @ J)
        se_q = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    except np.linalg.LinAlgError:
        se_q = np.full(best.x.size, np.inf)
    for (nm, s), qi, sq in zip(specs, best.x[2:], se_q[2:], strict=True):
        v = from_unit(s, float(qi))
        dv = abs(from_unit(s, min(1.0, float(qi) + sq)) - v) if math.isfinite(sq) else math.inf
        fit.standard_errors[f"{nm}.{s.name}"] = float(dv)
    fit.standard_errors["k_n_per_m"] = float(se_q[0] * k_sc)
    fit.standard_errors["c_ns_per_m"] = float(se_q[1] * c_ref)
    fit.wall_time_s = time.perf_counter() - t_start
    return fit


def event_rms_g(p: FitProblem, m60: np.ndarray) -> float:
    d = (m60 - p.a60)[p.event]
    return float(np.sqrt(np.mean(d * d)) / G)



def information_criterion(fit: CandidateFit, base: CandidateFit, noise: Noise) -> None:
    fit.delta_chi2_eff = base.chi2_eff - fit.chi2_eff
    fit.delta_ic = fit.delta_chi2_eff - (fit.n_params - base.n_params) * math.log(noise.n_eff)

