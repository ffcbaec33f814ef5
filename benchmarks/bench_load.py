"""Load: the node pipeline replayed N times in a row at full speed (zero lost messages by the
recording's sample count, identical results each time), and the peak memory (RSS) of analyze
and of the replay and each of its node processes for a 3.3 s, a 20 s and a 60 s record at
10 kHz (SYNTHETIC bench tests). Prints figures; asserts nothing.

    python benchmarks/bench_load.py [--runs 20] [--long-s 60]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).with_name("crash-pipeline")


def _proc_table() -> dict[int, tuple[int, str, float]]:
    """pid -> (parent pid, label, peak RSS MB so far) for every readable process."""
    table = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            status = (entry / "status").read_text()
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
        if "VmHWM" not in fields:
            continue
        words = [w.decode(errors="replace") for w in argv if w]
        label = next((w.rsplit(".", 1)[-1] for w in words if "crash_pipeline.nodes." in w),
                     " ".join(Path(w).name for w in words[1:3]))
        table[int(entry.name)] = (int(fields["PPid"]), label,
                                  int(fields["VmHWM"].split()[0]) / 1024)
    return table


def _peak_rss_mb(cmd: list[str]) -> tuple[float, dict[str, float], int]:
    """Wall time, peak RSS (VmHWM, sampled every 50 ms) of the command and of each process it
    starts, by name, and the exit code."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    peaks: dict[str, float] = {}
    while proc.poll() is None:
        table = _proc_table()
        family = {proc.pid}
        for _ in range(3):  # children and grandchildren
            family |= {pid for pid, (ppid, _, _) in table.items() if ppid in family}
        for pid in family & set(table):
            _, label, mb = table[pid]
            label = "command" if pid == proc.pid else label
            peaks[label] = max(peaks.get(label, 0.0), mb)
        time.sleep(0.05)
    return time.perf_counter() - t0, peaks, proc.returncode


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--long-s", type=float, default=60.0)
    args = ap.parse_args()
    from crash_pipeline.bench import scenarios
    from crash_pipeline.bench.export import write_synthetic
    from crash_pipeline.io.results_mcap import canonical_payloads

    bag = ROOT / "bags" / "pole_35kmh"
    with tempfile.TemporaryDirectory() as tmp:
        first = None
        lost_total = 0
        t0 = time.perf_counter()
        for i in range(args.runs):
            out = Path(tmp) / f"run{i}"
            proc = subprocess.run([str(EXE), "replay", str(bag), "--out", str(out),
                                   "--no-plots"], capture_output=True, text=True)
            if proc.returncode != 0:
                print(f"run {i}: FAILED ({proc.returncode}): {proc.stderr.strip()}")
                return 1
            payloads = canonical_payloads(out)
            from crash_pipeline.io.results_mcap import read_results

            n = sum(len(m.t_s) for m in read_results(out)["/crash_pipeline/kinematics"])
            lost_total += 33_008 - n
            same = first is None or payloads == first
            first = first or payloads
            report = json.loads((out / "report.json").read_text())
            print(f"run {i + 1:2d}: ok, samples recorded {n}, identical to run 1: {same}, "
                  f"max crush {report['kinematics']['max_crush_m']:.6f} m")
            if not same:
                return 1
        print(f"{args.runs} replays in {time.perf_counter() - t0:.1f} s, lost samples: "
              f"{lost_total}")

        print("peak RSS (MB) by process, for records of increasing length (a record longer "
              "than the 5 s analysis window is cropped to the event; the replay streams it "
              "whole from the bag):")
        lengths = [("3.3 s", None)] + [(f"{s:g} s", s) for s in (20.0, args.long_s)]
        for label, seconds in lengths:
            if seconds is None:
                target = bag
            else:
                sc = scenarios.pole_35kmh()
                sc.n_samples = int(seconds * 10_000)
                target = write_synthetic(sc, Path(tmp) / f"long{seconds:g}", overwrite=True)
            for command in ("analyze", "replay"):
                wall, peaks, rc = _peak_rss_mb([str(EXE), command, str(target), "--out",
                                                str(Path(tmp) / f"mem{label}{command}"),
                                                "--no-plots"])
                nodes = ", ".join(f"{k} {v:.0f}" for k, v in sorted(peaks.items())
                                  if k != "command")
                print(f"record {label:>6}: {command:7s} {wall:5.1f} s, exit {rc}, command "
                      f"{peaks.get('command', float('nan')):6.1f}" +
                      (f"; nodes: {nodes}" if nodes else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
