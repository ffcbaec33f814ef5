"""``crash-pipeline analyze`` (report.json + plots + HTML), serial vs worker processes.

Each run is a fresh process, as the command is: its wall time includes Python's start-up and
the imports. The serial run (``workers=1``: every part one after the other in one process, the
way ``analyze`` ran before it had workers) is the baseline; the parallel run uses one worker
per CPU (or ``--workers``). Both write the same files (test/workflow/test_analyze_parallel.py).

Per phase: serial = the time the phase took; parallel = the wall time its tasks ran in the
workers ("busy", they overlap) and when its last task finished ("done at", s from the start of
``analyze_bag``); "(CPU)" is the CPU time of those tasks: where it is well below the wall time,
the process waited for a core that others used. Runs alternate serial / parallel and the
medians are printed. Figures are measured in this run on this machine; no goal is asserted. On
a machine that others load, the parallel gain shrinks or turns into a loss (the workers share
the free cores, and the forkserver's imports cost a core's time too): quote the load with the
figures.

    python benchmarks/bench_analyze.py [--bags pole_35kmh oblique_104kmh_20deg] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: phase -> task name prefixes (of crash_pipeline.workflow.analyze's task graph)
PHASES = {"pulse fits": ("pulse_fits",), "models (1D, planar, 3D)": ("kelvin:", "planar",
                                                                     "spatial"),
          "diagnosis": ("diagnosis",), "plots": ("plot:",)}


def child(bag: Path, workers: int) -> dict:
    """One ``analyze`` as the command runs it, in this (fresh) process; its timings."""
    t0 = time.perf_counter()
    from crash_pipeline.workflow.analyze import analyze_bag

    t_import = time.perf_counter() - t0
    timings: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        analyze_bag(bag, out=Path(tmp) / "out", workers=workers, timings=timings)
    tasks = timings["tasks"]
    marks = timings["marks"]
    phases = {"imports (command)": t_import, "imports + read": marks["read"],
              "signals": marks["signals"] - marks["read"]}
    done_at = {"imports + read": marks["read"], "signals": marks["signals"]}
    cpu = {}
    for phase, prefixes in PHASES.items():
        mine = [t for n, t in tasks.items() if n.startswith(prefixes)]
        phases[phase] = sum(t.run_s for t in mine)
        cpu[phase] = sum(t.cpu_s for t in mine)
        done_at[phase] = max((t.finished_s for t in mine), default=0.0)
    return {"workers": timings["workers"], "phases": phases, "done_at": done_at, "cpu": cpu,
            "analyze_bag_s": timings["total_s"], "process_s": time.perf_counter() - t0}


def run_child(bag: Path, workers: int) -> dict:
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, __file__, "--child", str(bag), str(workers)],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["command_s"] = time.perf_counter() - t0      # with the interpreter's start-up
    return res


def _median(runs: list[dict], *keys: str) -> float:
    vals = []
    for r in runs:
        v = r
        for k in keys:
            v = v[k]
        vals.append(v)
    return statistics.median(vals)


def report(name: str, serial: list[dict], parallel: list[dict]) -> None:
    w = parallel[0]["workers"]
    print(f"\n{name}: serial (workers=1) vs {w} workers, median of {len(serial)} run(s) each")
    print(f"  {'phase':26s} {'serial [s]':>10s} {'(CPU)':>7s} {'busy [s]':>10s} {'(CPU)':>7s} "
          f"{'done at [s]':>12s}")
    for phase in serial[0]["phases"]:
        if phase == "imports (command)":
            continue
        s = _median(serial, "phases", phase)
        b = _median(parallel, "phases", phase)
        d = _median(parallel, "done_at", phase)
        if phase in serial[0]["cpu"]:
            sc = f"{_median(serial, 'cpu', phase):7.2f}"
            pc = f"{_median(parallel, 'cpu', phase):7.2f}"
        else:
            sc = pc = f"{'':7s}"
        print(f"  {phase:26s} {s:10.2f} {sc} {b:10.2f} {pc} {d:12.2f}")
    s_tot, p_tot = _median(serial, "analyze_bag_s"), _median(parallel, "analyze_bag_s")
    s_cmd, p_cmd = _median(serial, "command_s"), _median(parallel, "command_s")
    pad = " " * 27
    print(f"  {'analyze_bag (all phases)':26s} {s_tot:10.2f}{pad}{p_tot:12.2f}   "
          f"x{s_tot / p_tot:.2f}")
    print(f"  {'command (fresh process)':26s} {s_cmd:10.2f}{pad}{p_cmd:12.2f}   "
          f"x{s_cmd / p_cmd:.2f}")


def main() -> int:
    if len(sys.argv) == 4 and sys.argv[1] == "--child":
        print(json.dumps(child(Path(sys.argv[2]), int(sys.argv[3]))))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bags", nargs="+", default=["pole_35kmh", "oblique_104kmh_20deg"],
                    choices=sorted(p.name for p in (ROOT / "bags").iterdir() if p.is_dir()))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = ap.parse_args()
    load = os.getloadavg()
    print(f"{os.cpu_count()} CPUs; load average at start {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f} (others' work counts in every figure)")
    for name in args.bags:
        bag = ROOT / "bags" / name
        serial, parallel = [], []
        for _ in range(args.repeat):
            serial.append(run_child(bag, 1))
            parallel.append(run_child(bag, args.workers))
        report(name, serial, parallel)
    load = os.getloadavg()
    print(f"\nload average at the end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
