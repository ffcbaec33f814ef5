"""The node pipeline's speed on the sample pole test (SYNTHETIC).

Per batch size and mode (one process per node, the default, and ``--composed``: the nodes on
one executor in the replay's process), the median of ``--runs`` replays (default 1; the modes'
runs alternate, so that a change of the machine's load hits both) of: the wall time over the
record's duration (goal <= 1.0), and report.json's ``pipeline.timings``: start-up (command to
first batch), streaming (first batch published to the last one recorded, as samples per second
per channel; goal >= 500 k), the final summary (last batch recorded to summary received),
shutdown (summary to every node gone) and the total. Zero loss is checked by the recording's
sample count. ``--rate 1`` adds the batch latency (p50 / p99) and the late batches;
``--analyze`` also times the offline ``analyze`` for the replay/analyze ratio; the composed
wall time over the default's ends each batch size. ``--composed-executor multi`` spins the
composed nodes with a ``MultiThreadedExecutor`` (default: single-threaded); ``--window N`` sets
the flow control's batches in flight (default 8: on the pole sample 2 and 32 streamed slower,
32 because the diagnosis of the record then starts with the first batches). Figures are measured
in this run (a loaded machine shifts them all: compare ratios of one run); nothing is asserted.

    python benchmarks/bench_replay.py [--runs 3] [--batch 500 2000 5000] [--rate 1] [--analyze]
        [--mode multi_process composed] [--composed-executor single|multi] [--window 8]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from crash_pipeline.nodes.container import DEFAULT_EXECUTOR, EXECUTORS
from crash_pipeline.workflow.replay import COMPOSED, MULTI_PROCESS

ROOT = Path(__file__).resolve().parents[1]
POLE = ROOT / "bags" / "pole_35kmh"

COLUMNS = ("wall_s", "wall/record", "startup_s", "streaming_s", "samples_per_s_per_channel",
           "summary_s", "shutdown_s", "total_s")
PACED = ("batch_latency_ms_p50", "batch_latency_ms_p99", "late_batches")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1,
                    help="replays per batch size and mode (median)")
    ap.add_argument("--batch", type=int, nargs="+", default=[2000], help="batch sizes")
    ap.add_argument("--rate", type=float, default=0.0, help="0: as fast as possible; 1: real time")
    ap.add_argument("--analyze", action="store_true", help="also time analyze (no plots)")
    ap.add_argument("--mode", nargs="+", choices=(MULTI_PROCESS, COMPOSED),
                    default=[MULTI_PROCESS, COMPOSED], help="pipeline modes to time")
    ap.add_argument("--composed-executor", choices=tuple(EXECUTORS), default=DEFAULT_EXECUTOR,
                    help="executor of the composed nodes")
    ap.add_argument("--window", type=int, default=None,
                    help="flow control: batches in flight ahead of the recorder (default: "
                         "run_replay's)")
    args = ap.parse_args(argv)

    from crash_pipeline import read_test
    from crash_pipeline.io.results_mcap import read_results
    from crash_pipeline.nodes import container
    from crash_pipeline.workflow.replay import run_replay

    container.DEFAULT_EXECUTOR = args.composed_executor
    window = {} if args.window is None else {"window": args.window}

    test = read_test(POLE)
    n_ch = len(test.accel_axes) * 2 + len(test.gyro_axes)
    print(f"record: {test.duration_s:.3f} s, {test.n_samples} samples x {n_ch} channels; "
          f"median of {args.runs} run(s), rate {args.rate:g}; composed executor: "
          f"{args.composed_executor}")
    with tempfile.TemporaryDirectory() as tmp:
        t_analyze = None
        if args.analyze:
            from crash_pipeline.workflow.analyze import analyze_bag

            t0 = time.perf_counter()
            analyze_bag(POLE, out=Path(tmp) / "a", plots=False)
            t_analyze = time.perf_counter() - t0
            print(f"analyze (no plots): {t_analyze:.2f} s")
        cols = COLUMNS + (PACED if args.rate > 0 else ()) + ("lost",)
        print("batch mode          " + " ".join(f"{c:>14s}" for c in cols))
        for batch in args.batch:
            rows: dict[str, list[dict]] = {mode: [] for mode in args.mode}
            for i in range(args.runs):
                for mode in args.mode:
                    out = Path(tmp) / f"r{batch}-{mode}-{i}"
                    t0 = time.perf_counter()
                    _, report = run_replay(POLE, out=out, plots=False, batch_size=batch,
                                           rate=args.rate, progress=False,
                                           composed=mode == COMPOSED, **window)
                    wall = time.perf_counter() - t0
                    got = read_results(out)["/crash_pipeline/kinematics"]
                    row = dict(report["pipeline"]["timings"], wall_s=wall,
                               lost=test.n_samples - sum(len(m.t_s) for m in got))
                    row["wall/record"] = wall / test.duration_s
                    rows[mode].append(row)
            med = {mode: {c: statistics.median(r[c] for r in rs) for c in cols}
                   for mode, rs in rows.items()}
            for mode, m in med.items():
                print(f"{batch:5d} {mode:13s} " + " ".join(
                    f"{m[c]:14.3f}" if isinstance(m[c], float) else f"{m[c]:14d}"
                    for c in cols))
                if t_analyze:
                    print(f"      replay/analyze (wall): {m['wall_s'] / t_analyze:.2f}")
            if len(med) == 2:
                ratio = med[COMPOSED]["wall_s"] / med[MULTI_PROCESS]["wall_s"]
                print(f"      composed / multi_process (wall): {ratio:.2f}; wall/record "
                      f"{med[MULTI_PROCESS]['wall/record']:.2f} -> "
                      f"{med[COMPOSED]['wall/record']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
