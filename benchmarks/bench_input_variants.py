"""The blind oblique suites written as other test houses might write them (SYNTHETIC).

Run: .venv/bin/python benchmarks/bench_input_variants.py [--seeds 7100 7300 7500] [--cases 9]
     [--variants rate_20khz ...] [--physics] [--no-onset] [--workers 2]

Each suite case (``crash_pipeline.bench.suites.oblique_case``) is generated as it is and in
every variant of ``crash_pipeline.bench.variants`` (sample rate 20 / 5 kHz, 4 ms before
contact, a 6 s record, the mirror image with the barrier on the right), written as a bag and
analysed like a user's bag; the label is read only here, to score
(``bench_diagnosis_suites._score``). Printed per variant: cases analysed (none may be
refused), top-1, false positives on clean cases, sensors blamed for vehicle physics (must be
0), selections that fit worse than the baseline (must be 0), the largest exit speed and angle
errors, and how many selections differ from the case as generated. ``--no-onset``: the cases
without the generator's smooth force onset. ``--physics``: the physics variants instead
(``PHYSICS_VARIANTS``: speed, angle and mass past the suites' ranges; their labels are the
cases' own). Nothing is asserted.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_diagnosis_suites import _score  # noqa: E402

from crash_pipeline.bench import suites  # noqa: E402
from crash_pipeline.bench.export import write_synthetic_test  # noqa: E402
from crash_pipeline.bench.generate import generate  # noqa: E402
from crash_pipeline.bench.variants import PHYSICS_VARIANTS, VARIANTS  # noqa: E402
from crash_pipeline.errors import CrashInputError  # noqa: E402
from crash_pipeline.workflow.analyze import analyze_test  # noqa: E402

AS_GENERATED = "as_generated"
ALL_VARIANTS = VARIANTS | PHYSICS_VARIANTS


def _case(seed: int, index: int, no_onset: bool):
    sc = suites.oblique_case(seed, index)
    if no_onset:
        case = dict(sc.case)
        case["background"] = [b for b in case.get("background", []) if b != "soft_onset"]
        sc = dataclasses.replace(sc, onset_m=0.0, case=case)
    return sc


def _run(job: tuple[int, int, str, bool, str]) -> dict:
    seed, index, variant, no_onset, out = job
    sc = _case(seed, index, no_onset)
    test = generate(sc) if variant == AS_GENERATED else ALL_VARIANTS[variant](sc)
    bag = write_synthetic_test(test, Path(out) / variant / f"{seed}_{index}")
    truth = test.truth
    row = {"case": f"{seed}/{index}", "variant": variant, "label": sc.case["label"]}
    try:
        rep = analyze_test(bag).report
    except CrashInputError as err:
        return row | {"refused": str(err)}
    d = rep["diagnosis"]
    top1, fp, blamed = _score(sc.case["label"], d["selected"], sc.case.get("background", []),
                              d["final_model"].get("params"), truth)
    kin = (d.get("corrected_kinematics") or rep["kinematics"]).get("planar")
    row |= {"selected": d["selected"], "top1": top1, "false_positive": fp,
            "sensor_blamed": blamed,
            "worse": d["after"]["rmse_accel_g"] > d["before"]["rmse_accel_g"] + 1e-12}
    if kin is not None:
        row["exit_speed_err_pct"] = 100 * (kin["exit_speed_mps"] / truth["exit_speed_mps"] - 1)
        row["exit_angle_err_deg"] = kin["exit_angle_deg"] - truth["exit_angle_deg"]
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[7100, 7300, 7500])
    ap.add_argument("--cases", type=int, default=9)
    ap.add_argument("--variants", nargs="+", choices=list(ALL_VARIANTS))
    ap.add_argument("--physics", action="store_true")
    ap.add_argument("--no-onset", action="store_true")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    chosen = args.variants or list(PHYSICS_VARIANTS if args.physics else VARIANTS)
    variants = [AS_GENERATED, *chosen]
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(s, i, v, args.no_onset, tmp) for s in args.seeds for i in range(args.cases)
                for v in variants]
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(pool.map(_run, jobs))
    base = {r["case"]: r.get("selected") for r in rows if r["variant"] == AS_GENERATED}
    print(f"{len(args.seeds)} suites x {args.cases} cases{', no onset' if args.no_onset else ''};"
          f" {time.perf_counter() - t0:.0f} s")
    print(f"{'variant':15s} {'analysed':>8s} {'top-1':>7s} {'FP':>5s} {'blamed':>6s} "
          f"{'worse':>5s} {'speed %':>8s} {'angle':>6s} {'changed':>7s}")
    for v in variants:
        vr = [r for r in rows if r["variant"] == v]
        done = [r for r in vr if "refused" not in r]
        eff = [r for r in done if r["label"] != "clean"]
        clean = [r for r in done if r["label"] == "clean"]
        speed = max((abs(r["exit_speed_err_pct"]) for r in done if "exit_speed_err_pct" in r),
                    default=float("nan"))
        angle = max((abs(r["exit_angle_err_deg"]) for r in done if "exit_angle_err_deg" in r),
                    default=float("nan"))
        changed = sum(r.get("selected") != base[r["case"]] for r in done)
        print(f"{v:15s} {len(done):>4d}/{len(vr):<3d} {sum(r['top1'] for r in eff):>3d}/"
              f"{len(eff):<3d} {sum(r['false_positive'] for r in clean):>2d}/{len(clean):<2d} "
              f"{sum(r['sensor_blamed'] for r in done):>6d} {sum(r['worse'] for r in done):>5d} "
              f"{speed:>8.1f} {angle:>6.2f} {changed:>7d}")
        for r in vr:
            if "refused" in r:
                print(f"    {r['case']} REFUSED: {r['refused']}")
            elif r["sensor_blamed"] or r["worse"] or r["false_positive"]:
                print(f"    {r['case']} {r['label']}: {','.join(r['selected']) or '-'}"
                      f"{' (sensor blamed)' if r['sensor_blamed'] else ''}"
                      f"{' (fits worse)' if r['worse'] else ''}"
                      f"{' (false positive)' if r['false_positive'] else ''}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
