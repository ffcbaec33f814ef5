"""Writing a test's bag: rosbags one message at a time vs ``io.mcap_batch_writer`` (SYNTHETIC).

The sample pole test (33,008 samples, two IMU topics: 66,016 messages, zstd chunks) is written
with ``io.bag_writer.write_test_bag`` both ways, alternating, ``--repeat`` times each; the
plain way is the batched writer's own fallback (every message through ``Writer.write``). Both
files are checked to be the same bytes. Prints the medians and their ratio; nothing asserted.

    python benchmarks/bench_writer.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
POLE = ROOT / "bags" / "pole_35kmh"


def _write(test, folder: Path, batched: bool) -> tuple[float, bytes]:
    from crash_pipeline.io import mcap_batch_writer
    from crash_pipeline.io.bag_writer import write_test_bag

    plain = mcap_batch_writer._mcap_storage
    if not batched:
        mcap_batch_writer._mcap_storage = lambda writer: None  # the per-message fallback
    try:
        t0 = time.perf_counter()
        stamps = test.start_stamp_ns + np.round((test.t_s - test.t_s[0]) * 1e9).astype(np.int64)
        bag = write_test_bag(folder / "bag", stamps_ns=stamps, accel1_mps2=test.accel1_mps2,
                             accel2_mps2=test.accel2_mps2, gyro_radps=test.gyro_radps,
                             params=test.params)
        dt = time.perf_counter() - t0
    finally:
        mcap_batch_writer._mcap_storage = plain
    return dt, b"".join(p.read_bytes() for p in sorted(bag.glob("*.mcap")))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from crash_pipeline.io.bag_reader import read_test

    test = read_test(POLE)
    times: dict[bool, list[float]] = {True: [], False: []}
    files: dict[bool, bytes] = {}
    for _ in range(args.repeat):
        for batched in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                dt, data = _write(test, Path(tmp), batched)
            times[batched].append(dt)
            files[batched] = data
    same = files[True] == files[False]
    plain, batch = statistics.median(times[False]), statistics.median(times[True])
    print(f"write_test_bag of {POLE.name}: {2 * test.t_s.size} IMU messages, median of "
          f"{args.repeat}")
    print(f"  rosbags, one message at a time   {plain:6.2f} s")
    print(f"  mcap_batch_writer                {batch:6.2f} s   x{plain / batch:.1f}")
    print(f"  same bytes: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
