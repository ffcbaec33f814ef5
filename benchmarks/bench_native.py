"""The compiled inner loops (``core/native``) against their Python reference, in one run.

Each measurement is a fresh process running ``analyze`` of a sample bag serially
(``CRASH_PIPELINE_WORKERS=1``) without plots, once with the compiled kernels and once with
``CRASH_PIPELINE_NATIVE=0`` (the same code's Python loops, the state before the kernels),
alternating, ``--repeat`` times; the medians and their ratio are printed, with the time of the
diagnosis alone and the ``report.json`` files compared byte for byte (they must be equal: the
kernels give the same floats). Figures are measured in this run; nothing is asserted.

    python benchmarks/bench_native.py [--bags pole_35kmh oblique_104kmh_20deg] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, sys, time
t0 = time.perf_counter()
from crash_pipeline.workflow.analyze import analyze_bag
timings = {}
analyze_bag(sys.argv[1], out=sys.argv[2], plots=False, workers=1, timings=timings)
tasks = timings["tasks"]
diag = sum(t.run_s for name, t in tasks.items() if name.startswith("diagnosis"))
print(json.dumps({"wall_s": time.perf_counter() - t0, "diagnosis_s": diag}))
"""


def run(bag: Path, out: Path, native: bool) -> dict:
    env = dict(os.environ, CRASH_PIPELINE_WORKERS="1", OPENBLAS_NUM_THREADS="1",
               CRASH_PIPELINE_NATIVE="1" if native else "0")
    proc = subprocess.run([sys.executable, "-c", CHILD, str(bag), str(out)], env=env,
                          capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bags", nargs="+", default=["pole_35kmh", "oblique_104kmh_20deg"])
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f}; serial analyze --no-plots, median of "
          f"{args.repeat}")
    print(f"{'bag':24s} {'python s':>9s} {'compiled s':>10s} {'ratio':>6s} "
          f"{'diag py':>8s} {'diag C':>7s} {'ratio':>6s}  report.json")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.bags:
            bag = ROOT / "bags" / name
            res: dict[bool, list[dict]] = {True: [], False: []}
            for i in range(args.repeat):
                for native in (False, True):
                    res[native].append(run(bag, Path(tmp) / f"{name}_{native}_{i}", native))
            same = all((Path(tmp) / f"{name}_True_{i}" / "report.json").read_bytes()
                       == (Path(tmp) / f"{name}_False_{i}" / "report.json").read_bytes()
                       for i in range(args.repeat))

            py, c = _median(res[False], "wall_s"), _median(res[True], "wall_s")
            dpy, dc = _median(res[False], "diagnosis_s"), _median(res[True], "diagnosis_s")
            print(f"{name:24s} {py:9.1f} {c:10.1f} {py / c:6.2f} {dpy:8.1f} {dc:7.1f} "
                  f"{dpy / dc:6.2f}  {'identical' if same else 'DIFFER'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
