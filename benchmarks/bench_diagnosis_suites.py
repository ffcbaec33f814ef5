"""The randomised oblique and frontal suites of the bench, diagnosed blind.

Run: .venv/bin/python benchmarks/bench_diagnosis_suites.py [--oblique N] [--frontal N]
     [--clean N] [--seed S] [--no-onset] [--json OUT]

Each case (``crash_pipeline.bench.suites``: oblique barrier tests 20-30 m/s, 15-25 deg,
900-1800 kg; frontal tests with a rolling resistance after separation in every case; clean
cases and one effect per case at a plausible strength) is written as a bag and goes through
``crash_pipeline.workflow.analyze.analyze_test`` exactly like a user's bag. The label in the
truth sidecar is read only here, to score.

Prints per suite: how many were analysed (none may be refused), top-1 (the first crash-phase
effect selected equals the label; for ``rolling_resistance`` and ``clean`` cases see below),
false positives on clean cases (any crash-phase or sensor effect selected; the truth's
background physics, ``rolling_resistance`` and a ``soft_onset``, is allowed), sensor effects
selected where the label is vehicle physics (must be 0), selections that fit worse than the
baseline (must be 0), the median after/before acceleration RMSE, the planar exit speed and
angle errors against the truth (corrected kinematics when a sensor effect was selected) and
the wall time. ``--no-onset``: the same cases without the generator's smooth force onset
(every suite case has one; a generator we did not write need not), so that a soft onset found
is an error there.

``--trace``: also diagnoses each effect case's twin, the same test without its labelled effect
(same car, sensors and noise), and takes as the effect's *trace* how much more misfit the
diagnosis' reference (the baseline refit, on the drag when the label is not the drag) leaves on
the case than on its twin, in effective chi2 (the reference fitted with the case's background
physics, a drag and a soft onset, beside it), less the IC penalty of the labelled effect's
extra parameters (``dp ln(n_eff)``). A case whose trace stays within the IC threshold, and whose
effect the diagnosis' own fit did not find significant either, leaves nothing a selection could
find: no extension of this baseline can name it. Printed beside top-1 as "top-1 of the
detectable cases"; the misses that remain are the diagnosis' own.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from crash_pipeline.bench import suites
from crash_pipeline.core import effects as fx
from crash_pipeline.errors import CrashInputError
from crash_pipeline.workflow.analyze import analyze_test

ENVIRONMENT = "environment"


def _score(label: str, selected: list[str], background: list[str],
           fitted: dict[str, float] | None = None, truth: dict | None = None
           ) -> tuple[bool, bool, bool]:
    """(top-1 right, false positive, a sensor blamed) for one case. The truth's background
    physics (a drag, a soft onset) may be found; it is neither a hit nor an error. A clock
    offset counts only with the truth's sign (an early clock named late is no hit)."""
    crash = [e for e in selected if fx.effect(e).kind != ENVIRONMENT and e not in background]
    if label == "time_offset" and crash and crash[0] == label and fitted and truth:
        true_s = truth["effects"]["time_offset"]["offset_s"]
        if fitted.get("time_offset.offset_s", 0.0) * true_s <= 0.0:
            return False, False, False
    blamed = any(fx.effect(e).is_sensor_effect for e in crash) and (
        label == "clean" or not fx.effect(label).is_sensor_effect)
    if label == "clean":
        return not crash, bool(crash), blamed
    if label == "rolling_resistance":
        return (not crash and "rolling_resistance" in selected), bool(crash), blamed
    return bool(crash) and crash[0] == label, False, blamed


def _twin(sc):
    """``sc`` without its labelled effect: the same car, sensors and noise."""
    effects = {k: v for k, v in sc.effects.items() if k != sc.case["label"]}
    return dataclasses.replace(sc, effects=effects)


def _reference_problem(res, settings: dict):
    """The diagnosis' fit problem of one analysed test and its baseline (k0, c0), built by the
    same workflow functions ``analyze`` uses."""
    from crash_pipeline.core.diagnosis.planar import PlanarFitProblem
    from crash_pipeline.core.diagnosis.problem import FitProblem
    from crash_pipeline.workflow.diagnose import diagnosis_data
    from crash_pipeline.workflow.diagnose_planar import planar_diagnosis_data, planar_reason

    a = res.analysis
    span = (settings["domain_end_s"], settings["pre_s"], settings["fit_rate_hz"])
    if planar_reason(a.test) is not None:
        data, k0, c0 = planar_diagnosis_data(a.test, a.config, a.contact_time_s,
                                             a.impact_speed_mps)
        return PlanarFitProblem(data, *span), k0, c0
    params = res.models.kelvin["kelvin"].identification.params
    return FitProblem(diagnosis_data(a), *span), params["k_n_per_m"], params["c_ns_per_m"]


def _noise(p, k0: float, c0: float):
    """The diagnosis' noise estimate of problem ``p`` about its baseline (core.diagnosis)."""
    from crash_pipeline.core.cfc import cfc_filter

    b = p.simulate(k0, c0, {}).accel_mps2
    b60 = p.filtered(b)
    b180 = np.concatenate([cfc_filter(part, p.fs, 180)
                           for part in np.split(b, len(b60) // p.t.size)])
    return p.estimate_noise(b60, b180)


def _trace(case, twin, label: str, background: list[str]) -> tuple[float, bool]:
    """(trace in effective chi2, detectable) of the labelled effect (module docstring). Both
    records are weighed alike, by the case's noise estimate and by the twin's (an effect that
    moves the phases moves the weights too: a rest that starts later); the larger counts. The
    effect is detectable too when the diagnosis' own fit of it was significant."""
    from crash_pipeline.core.diagnosis.fitting import fit_candidate, test_scale

    result = case.diagnosis.result
    p, k0, c0 = _reference_problem(case, result.settings)
    q, k1, c1 = _reference_problem(twin, result.settings)
    if q.t.size != p.t.size:
        raise RuntimeError(f"{label}: the twin's fit domain differs from the case's")
    # the reference carries the case's background physics (a drag, a soft onset): the
    # labelled effect is to be found beside it
    extra = tuple(e for e in background if e != label and e in fx.names_for(p.baseline))
    subsets = {tuple(e for i, e in enumerate(extra) if m >> i & 1)
               for m in range(1 << len(extra))}
    threshold = result.settings["ic_threshold"]
    own = next((f for f in result.candidates if f.effects == (label,)), None)
    # what it was fitted on: the drag's fit, or the baseline's
    on = next((f for f in result.candidates if own is not None and own.context
               and f.effects == own.context), result.baseline_refit)
    dp = own.n_params - on.n_params if own is not None else 1
    traces = []
    for noise in (_noise(p, k0, c0), _noise(q, k1, c1)):
        p.w = q.w = 1.0 / noise.sigma_mps2

        def reference(prob, k, c, noise=noise) -> float:
            # from each of the effects' own starts, as the diagnosis fits them
            scale = test_scale(prob.data, k, c, prob.baseline)
            best = math.inf
            for names in subsets:
                starts = [{}]
                for e in names:
                    starts = [a | b for a in starts
                              for b in (fx.effect(e).starts(scale, math.nan) or [{}])]
                best = min(best, fit_candidate(prob, noise, names, k, c, starts=starts,
                                               max_nfev=60).chi2_eff)
            return best

        traces.append(reference(p, k0, c0) - reference(q, k1, c1)
                      - dp * math.log(noise.n_eff))
    trace = max(traces)
    # its IC gain over what it was fitted on (the report's is against the plain baseline)
    found = (own is not None and own.plausible
             and on.chi2_eff - own.chi2_eff - dp * math.log(result.noise.n_eff) > threshold)
    return trace, trace > threshold or found


def run_suite(name: str, cases, out: Path, trace: bool = False) -> dict:
    cases = list(cases)
    bags = suites.write_suite(cases, out / name)
    twins = {}
    if trace:
        effect_cases = [sc for sc in cases if sc.case["label"] != "clean"]
        for sc, bag in zip(effect_cases,
                           suites.write_suite(map(_twin, effect_cases), out / (name + "_twin")),
                           strict=True):
            twins[sc.test_id] = bag
    rows = []
    for bag in bags:
        truth = json.loads(bag.with_name(bag.name + ".truth.json").read_text())
        label = truth["case"]["label"]
        t0 = time.perf_counter()
        try:
            result = analyze_test(bag)
            rep = result.report
        except CrashInputError as err:
            rows.append({"test": bag.name, "label": label, "refused": str(err)})
            print(f"  {bag.name:28s} {label:20s} REFUSED: {err}", flush=True)
            continue
        d = rep["diagnosis"]
        top1, fp, blamed = _score(label, d["selected"], truth["case"].get("background", []),
                                  d["final_model"].get("params"), truth)
        row = {"test": bag.name, "label": label, "selected": d["selected"],
               "baseline": d["baseline"], "top1": top1, "false_positive": fp,
               "sensor_blamed": blamed,
               "ratio": d["after"]["rmse_accel_g"] / d["before"]["rmse_accel_g"],
               "worse": d["after"]["rmse_accel_g"] > d["before"]["rmse_accel_g"] + 1e-12,
               "wall_s": time.perf_counter() - t0, "diag_s": d["wall_time_s"]}
        if bag.name in twins:
            row["trace_chi2_eff"], row["detectable"] = _trace(
                result, analyze_test(twins[bag.name], diagnose=False), label,
                truth["case"].get("background", []))
        kin = d.get("corrected_kinematics") or rep["kinematics"]
        if "planar" in kin and truth.get("exit_speed_mps") is not None:
            row["exit_speed_err_rel"] = (kin["planar"]["exit_speed_mps"]
                                         / truth["exit_speed_mps"] - 1.0)
            row["exit_angle_err_deg"] = (kin["planar"]["exit_angle_deg"]
                                         - truth["exit_angle_deg"])
        rows.append(row)
        print(f"  {bag.name:28s} {label:20s} -> {','.join(d['selected']) or '-':40s} "
              f"{'ok' if top1 else 'MISS'} ratio {row['ratio']:.2f} {row['wall_s']:.0f} s"
              + (f" trace {row['trace_chi2_eff']:.0f}{'' if row['detectable'] else ' (none)'}"
                 if "detectable" in row else ""), flush=True)
    done = [r for r in rows if "refused" not in r]
    eff = [r for r in done if r["label"] != "clean"]
    clean = [r for r in done if r["label"] == "clean"]
    summary = {
        "suite": name, "cases": len(rows), "analysed": len(done),
        "top1": sum(r["top1"] for r in eff) / max(len(eff), 1), "effect_cases": len(eff),
        "false_positives": sum(r["false_positive"] for r in clean), "clean_cases": len(clean),
        "worse_than_baseline": sum(r["worse"] for r in done),
        "sensor_blamed_for_vehicle_physics": sum(r["sensor_blamed"] for r in done),
        "median_rmse_ratio": statistics.median(r["ratio"] for r in done) if done else None,
        "median_wall_s": statistics.median(r["wall_s"] for r in done) if done else None,
    }
    seen = [r for r in eff if r.get("detectable")]
    if any("detectable" in r for r in eff):
        summary["detectable_cases"] = len(seen)
        summary["top1_detectable"] = sum(r["top1"] for r in seen) / max(len(seen), 1)
    speed = [abs(r["exit_speed_err_rel"]) for r in done if "exit_speed_err_rel" in r]
    angle = [abs(r["exit_angle_err_deg"]) for r in done if "exit_angle_err_deg" in r]
    if speed:
        summary["exit_speed_err_max_pct"] = 100 * max(speed)
        summary["exit_angle_err_max_deg"] = max(angle)
    print(json.dumps(summary, indent=1), flush=True)
    return {"summary": summary, "rows": rows}


def without_onset(cases):
    """``cases`` without the smooth force onset (nor its listing as background physics)."""
    for sc in cases:
        case = dict(sc.case)
        case["background"] = [b for b in case.get("background", []) if b != "soft_onset"]
        yield dataclasses.replace(sc, onset_m=0.0, case=case)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--oblique", type=int, default=9)
    ap.add_argument("--frontal", type=int, default=8)
    ap.add_argument("--clean", type=int, default=0)
    ap.add_argument("--seed", type=int, default=7100)
    ap.add_argument("--no-onset", action="store_true",
                    help="the cases without the generator's smooth force onset")
    ap.add_argument("--trace", action="store_true",
                    help="also diagnose each case's twin without its effect (module docstring)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    out = {}
    vary = without_onset if args.no_onset else list
    with tempfile.TemporaryDirectory() as tmp:
        if args.oblique:
            out["oblique"] = run_suite(
                "oblique", vary(suites.oblique_suite(args.oblique, args.seed)), Path(tmp),
                args.trace)
        if args.clean:
            out["oblique_clean"] = run_suite(
                "oblique_clean", vary(suites.oblique_clean_suite(args.clean, args.seed)),
                Path(tmp), args.trace)
        if args.frontal:
            out["frontal"] = run_suite(
                "frontal", vary(suites.frontal_suite(args.frontal, args.seed)), Path(tmp),
                args.trace)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
