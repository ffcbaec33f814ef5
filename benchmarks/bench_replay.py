"""The node pipeline's speed on the sample pole test (SYNTHETIC).

Every replay runs in a fresh process as the ``crash-pipeline replay`` executable (interpreter
start, imports, the run, exit): its wall time is what a user waits for. Per batch size and mode (one
process per node, the default, and ``--composed``: the nodes on one executor in the replay's
process), the median of ``--runs`` replays (default 1; modes and trees alternate, so that a
change of the machine's load hits all) of: the wall time over the record's duration (goal
<= 1.0), and report.json's ``pipeline.timings``: start-up (command to first batch), streaming
(first batch published to the last one recorded, as samples per second per channel; goal
>= 500 k), the final summary (last batch recorded to summary received), shutdown (summary to
every node gone) and the total. Zero loss is checked by the recording's sample count.
``--rate 1`` adds the batch latency (p50 / p99) and the late batches; ``--analyze`` also times
a fresh ``analyze --no-plots`` (goal <= 2 s). ``--tree DIR`` (repeatable) times the same in
another checkout of the package (its C extensions built in place: ``python setup.py build_ext
--inplace``) for a before/after ratio in one run. ``--composed-executor single|multi`` spins
the composed nodes with a ``SingleThreadedExecutor`` / ``MultiThreadedExecutor`` instead of the
events executor; ``--window N`` sets the flow control's
batches in flight (default 8). Figures are measured in this run (a loaded machine shifts them
all: compare ratios of one run); nothing is asserted.

    python benchmarks/bench_replay.py [--runs 3] [--batch 500 2000 5000] [--rate 1] [--analyze]
        [--mode multi_process composed] [--tree ../old] [--composed-executor events|single|multi]
        [--window 8] [--long-s 60]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
POLE = ROOT / "bags" / "pole_35kmh"
MULTI_PROCESS, COMPOSED = "multi_process", "composed"
#: a run that takes longer counts as failed (the figures say how many)
RUN_TIMEOUT_S = 180.0

COLUMNS = ("wall_s", "wall/record", "startup_s", "streaming_s", "samples_per_s_per_channel",
           "summary_s", "shutdown_s", "total_s")
PACED = ("batch_latency_ms_p50", "batch_latency_ms_p99", "late_batches")

#: one replay as a user runs it: the ``crash-pipeline`` executable's own entry point
COMMAND = "import sys; from crash_pipeline.cli import console_main; sys.exit(console_main())"
#: one replay through the Python API (for what the command has no option for: the composed
#: executor kind, the flow-control window); prints its timings and the recorded sample count
REPLAY = """
import json, sys
from crash_pipeline.nodes import container
from crash_pipeline.workflow.replay import run_replay
from crash_pipeline.io.results_mcap import read_results
a = json.loads(sys.argv[1])
container.DEFAULT_EXECUTOR = a.pop("executor")
out = a.pop("out")
_, report = run_replay(a.pop("bag"), out=out, plots=False, progress=False, **a)
got = read_results(out)["/crash_pipeline/kinematics"]
print(json.dumps(dict(report["pipeline"]["timings"], recorded=sum(len(m.t_s) for m in got))))
"""
def _fresh(code: str, args: list[str], tree: Path | None) -> tuple[float, str]:
    """Run ``code`` in a fresh interpreter (``tree``: with that checkout first on the path);
    returns its wall time and its last output line."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree), env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep)
    t0 = time.perf_counter()
    try:
        # from a neutral folder: ``python -c`` puts the working folder first on the path,
        # which would shadow ``tree``
        done = subprocess.run([sys.executable, "-c", code, *args], env=env,
                              cwd=tempfile.gettempdir(), capture_output=True, text=True,
                              timeout=RUN_TIMEOUT_S)
    except subprocess.TimeoutExpired as err:
        tail = (err.stderr or b"")[-3000:]
        print(f"bench_replay: a run did not end within {RUN_TIMEOUT_S:g} s "
              f"({tree or 'this tree'}); its stderr:\n"
              f"{tail.decode() if isinstance(tail, bytes) else tail}", file=sys.stderr)
        return math.nan, ""
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        print(f"bench_replay: a run failed ({tree or 'this tree'}):\n{done.stderr[-3000:]}",
              file=sys.stderr)
        return math.nan, ""
    lines = done.stdout.strip().splitlines()
    return wall, lines[-1] if lines else ""


def _command(spec: dict, tree: Path | None) -> tuple[float, dict | None]:
    """``crash-pipeline replay`` in a fresh process (its wall time), then its report's
    timings and the recorded sample count, read here (not timed)."""
    from crash_pipeline.io.results_mcap import read_results

    cmd = ["replay", spec["bag"], "--out", spec["out"], "--no-plots", "--batch-size",
           str(spec["batch_size"]), "--rate", str(spec["rate"])]
    wall, _ = _fresh(COMMAND, cmd + (["--composed"] if spec["composed"] else []), tree)
    if math.isnan(wall):
        return wall, None
    report = json.loads((Path(spec["out"]) / "report.json").read_text())
    got = read_results(spec["out"])["/crash_pipeline/kinematics"]
    return wall, dict(report["pipeline"]["timings"], recorded=sum(len(m.t_s) for m in got))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1,
                    help="replays per batch size, mode and tree (median)")
    ap.add_argument("--batch", type=int, nargs="+", default=[2000], help="batch sizes")
    ap.add_argument("--rate", type=float, default=0.0, help="0: as fast as possible; 1: real time")
    ap.add_argument("--analyze", action="store_true", help="also time analyze (no plots)")
    ap.add_argument("--mode", nargs="+", choices=(MULTI_PROCESS, COMPOSED),
                    default=[MULTI_PROCESS, COMPOSED], help="pipeline modes to time")
    ap.add_argument("--tree", type=Path, action="append", default=[],
                    help="another checkout to time the same way (before/after)")
    ap.add_argument("--composed-executor", choices=("events", "single", "multi"),
                    default="events",
                    help="executor of the composed nodes")
    ap.add_argument("--window", type=int, default=None,
                    help="flow control: batches in flight ahead of the recorder (default: "
                         "run_replay's)")
    ap.add_argument("--long-s", type=float, default=None,
                    help="replay a SYNTHETIC record of this many seconds (the pole scenario "
                         "run on: the steady state, where start and end of the stream weigh "
                         "little) instead of the pole sample")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        bag = POLE if args.long_s is None else _long_record(args.long_s, Path(tmp))
        return _bench(args, bag)


def _long_record(seconds: float, folder: Path) -> Path:
    from crash_pipeline.bench import scenarios
    from crash_pipeline.bench.export import write_synthetic

    sc = scenarios.pole_35kmh()
    sc.n_samples = int(seconds * sc.sample_rate_hz)
    return write_synthetic(sc, folder / f"pole_{seconds:g}s", overwrite=True)


def _bench(args: argparse.Namespace, bag: Path) -> int:
    from crash_pipeline import read_test

    test = read_test(bag)
    n_ch = len(test.accel_axes) * 2 + len(test.gyro_axes)
    trees: list[Path | None] = [None, *args.tree]
    label = {tree: "this" if tree is None else tree.name for tree in trees}
    print(f"record: {bag.name}, {test.duration_s:.3f} s, {test.n_samples} samples x {n_ch} "
          "channels; "
          f"median of {args.runs} run(s), each in a fresh process; rate {args.rate:g}; "
          f"composed executor: {args.composed_executor}")
    with tempfile.TemporaryDirectory() as tmp:
        if args.analyze:
            walls: dict[Path | None, list[float]] = {tree: [] for tree in trees}
            for i in range(args.runs):
                for tree in trees:
                    wall, _ = _fresh(COMMAND, ["analyze", str(bag), "--out", f"{tmp}/a{i}",
                                               "--no-plots"], tree)
                    walls[tree].append(wall)
            for tree in trees:
                print(f"analyze --no-plots [{label[tree]}]: "
                      f"{statistics.median(walls[tree]):.2f} s (fresh process)")
        cols = COLUMNS + (PACED if args.rate > 0 else ()) + ("lost",)
        print("batch tree   mode          " + " ".join(f"{c:>14s}" for c in cols))
        for batch in args.batch:
            rows: dict[tuple, list[dict]] = {(t, m): [] for t in trees for m in args.mode}
            failed = {key: 0 for key in rows}
            for i in range(args.runs):
                for tree in trees:
                    for mode in args.mode:
                        spec = dict(bag=str(bag), out=f"{tmp}/r{batch}-{mode}-{i}-"
                                    f"{len(rows[tree, mode])}-{label[tree]}",
                                    batch_size=batch, rate=args.rate,
                                    composed=mode == COMPOSED,
                                    executor=args.composed_executor)
                        if args.window is not None:
                            spec["window"] = args.window
                        if args.window is None and args.composed_executor == "events":
                            wall, row = _command(spec, tree)
                        else:
                            wall, line = _fresh(REPLAY, [json.dumps(spec)], tree)
                            row = json.loads(line) if line else None
                        if row is None:
                            failed[tree, mode] += 1
                            continue
                        row = dict(row, wall_s=wall)
                        row["lost"] = test.n_samples - row.pop("recorded")
                        row["wall/record"] = wall / test.duration_s
                        rows[tree, mode].append(row)
            med = {key: {c: statistics.median(r[c] for r in rs) for c in cols}
                   for key, rs in rows.items() if rs}
            for key, n in failed.items():
                if n:
                    print(f"      [{label[key[0]]}] {key[1]}: {n} of {args.runs} run(s) failed")
            for (tree, mode), m in med.items():
                print(f"{batch:5d} {label[tree]:6s} {mode:13s} " + " ".join(
                    f"{m[c]:14.3f}" if isinstance(m[c], float) else f"{m[c]:14d}"
                    for c in cols))
            for tree in trees:
                if (tree, COMPOSED) in med and (tree, MULTI_PROCESS) in med:
                    mp, co = med[tree, MULTI_PROCESS], med[tree, COMPOSED]
                    print(f"      [{label[tree]}] composed / multi_process (wall): "
                          f"{co['wall_s'] / mp['wall_s']:.2f}")
            for tree in trees[1:]:
                for mode in args.mode:
                    before, after = med[tree, mode], med[None, mode]
                    print(f"      {mode}: {label[tree]} -> this (wall): {before['wall_s']:.2f} "
                          f"-> {after['wall_s']:.2f} s = {before['wall_s'] / after['wall_s']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
