"""Read a recorded crash test exactly as BAGS.md defines it, into a validated :class:`CrashTest`.

Accepted: a rosbag2 directory (``metadata.yaml`` + MCAP or sqlite3 storage) or a bare ``.mcap``
file with ROS 2 (``ros2msg``/CDR) schemas. Every bad input raises one
:class:`~crash_pipeline.errors.CrashInputError` whose one-line message names the file, topic or
key; nothing else escapes for bad files (a corrupt storage file can make the third-party
readers raise almost anything, so storage access is wrapped as a whole).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from crash_pipeline.core.record import CrashTest, EventWindow
from crash_pipeline.errors import CrashInputError
from crash_pipeline.io.mcap_blocks import iter_blocks
from crash_pipeline.io.params import CrashParams, load_params_file, parse_params_yaml

IMU1 = "/crash/imu1"
IMU2 = "/crash/imu2"
SPEED = "/crash/speed"
IMU_TYPE = "sensor_msgs/msg/Imu"
SPEED_TYPE = "geometry_msgs/msg/TwistStamped"
EXPECTED_TYPES = {IMU1: IMU_TYPE, IMU2: IMU_TYPE, SPEED: SPEED_TYPE}
PARAMS_CUSTOM_KEY = "crash_pipeline.params_yaml"

MIN_SAMPLES = 100
# Sample-clock tolerance: a data acquisition clock is crystal-accurate, stamps are integer ns,
# so any step more than 1 % away from the median period is a timing fault, not rounding.
JITTER_TOLERANCE = 0.01


#: Imu messages are decoded in chunks as they are read, so a long record never holds all its
#: raw messages at once (a 60 s record is 1.2 million of them).
DECODE_CHUNK = 20_000
#: The event finder's block: the crash is where the mean |a_x| over 10 ms is largest.
ENVELOPE_BLOCK_S = 0.010


def default_params_path(bag: Path) -> list[Path]:
    """Default ``--params`` locations: ``BAG.params.yaml``, then ``<stem>.params.yaml``."""
    first = bag.with_name(bag.name + ".params.yaml")
    out = [first]
    if bag.suffix == ".mcap":
        out.append(bag.with_name(bag.stem + ".params.yaml"))
    return out


def read_test(bag: str | Path, params: str | Path | None = None,
              window: EventWindow | None = None) -> CrashTest:
    """Read and validate a recorded crash test (BAGS.md).

    Args:
        bag: rosbag2 directory or bare ``.mcap`` file.
        params: ROS 2 parameters YAML; default ``BAG.params.yaml`` beside the bag, then the
            parameters embedded in the bag's ``metadata.yaml`` custom data.
        window: keep only the crash event of a long record (see :class:`EventWindow`); the
            default keeps the whole record. Either way every message is validated, and memory
            is bounded by what is kept: the bag is streamed in chunks of ``DECODE_CHUNK``.

    Returns:
        The validated record: per-channel numpy arrays on one time base, in SI units.

    Raises:
        CrashInputError: for every bad input, with a one-line message naming the file, topic
            or key.
    """
    bag = Path(bag)
    spill_ns = None if window is None else int(window.length_s * 1e9)
    scan = _scan(bag, spill_ns=spill_ns)
    test_params, rate_hz = scan.finish(params)
    if window is None or not scan.spilled:
        kept = scan
    else:
        # the record is longer than the window: find the event, then read that part again
        anchor_s = test_params.contact_time_s
        if anchor_s is None:
            anchor_s = scan.imu[IMU1].envelope_peak_s()
        one = scan.imu[IMU1]
        duration_s = (one.last_stamp - one.first_stamp) / 1e9
        if not 0.0 <= anchor_s <= duration_s:
            raise CrashInputError(bag, f"contact_time_s = {anchor_s:g} s lies outside the "
                                  f"record (0 .. {duration_s:g} s)")
        i0, i1 = window.index_range(anchor_s, rate_hz, one.count)
        half_ns = 0.5e9 / rate_hz
        keep_ns = (one.first_stamp + i0 * 1e9 / rate_hz - half_ns,
                   one.first_stamp + (i1 - 1) * 1e9 / rate_hz + half_ns)
        # log time = header.stamp (BAGS.md): read only the storage chunks around the window;
        # if a recorder stamped log times differently, read everything and select by stamp
        margin_ns = 1_000_000_000
        kept = _scan(bag, keep_ns=keep_ns, spill_ns=None, validate=False,
                     log_range_ns=(int(keep_ns[0]) - margin_ns, int(keep_ns[1]) + margin_ns))
        if kept.imu[IMU1].kept_rows() != i1 - i0:
            kept = _scan(bag, keep_ns=keep_ns, spill_ns=None, validate=False)
    return scan.build(kept, test_params, rate_hz, window)


def iter_record(test: CrashTest) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray | None,
                                                  np.ndarray]]:
    """The whole record behind ``test``, in chunks: ``(t_s, accel1, accel2, gyro)``.

    For a record read whole, its arrays (one chunk). For a cropped one (``read_test`` with an
    EventWindow), the bag is streamed again chunk by chunk, so replaying a long record never
    holds it in memory. Unmeasured axes are NaN, as in the CrashTest. The bag was validated
    when ``test`` was read; it is read again as it is now.
    """
    if not test.is_cropped:
        yield test.t_s, test.accel1_mps2, test.accel2_mps2, test.gyro_radps
        return
    bag, p = Path(test.source), test.params
    tracks = {IMU1: _ImuTrack(bag, IMU1, None, None, validate=False, envelope=False)}
    if test.accel2_mps2 is not None:
        tracks[IMU2] = _ImuTrack(bag, IMU2, None, None, validate=False, envelope=False)
    queues: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {t: [] for t in tracks}

    def ready():
        while all(queues.values()):
            n = min(q[0][0].size for q in queues.values())
            parts = {}
            for topic, q in queues.items():
                s, a, g = q[0]
                parts[topic] = (s[:n], a[:n], g[:n])
                q[0] = (s[n:], a[n:], g[n:])
                if not q[0][0].size:
                    q.pop(0)
            s1, a1, g1 = parts[IMU1]
            a2 = _mask(parts[IMU2][1], p.accel_axes) if IMU2 in parts else None
            yield ((s1 - test.start_stamp_ns) / 1e9, _mask(a1, p.accel_axes), a2,
                   _mask(g1, p.gyro_axes))

    for kind, topic, value in _iter_raw(bag, {}):
        if kind == "connection" or topic not in tracks:
            continue
        track = tracks[topic]
        track.add_rows(value) if kind == "rows" else track.add(value)
        if track.kept:
            queues[topic].extend(track.kept)
            track.kept = []
            yield from ready()
    for topic, track in tracks.items():
        track.flush()
        queues[topic].extend(track.kept)
        track.kept = []
    yield from ready()


# --- streaming scan ------------------------------------------------------------------------------

class _ImuTrack:
    """One Imu topic, chunk by chunk: validated as it streams, rows kept only in a range."""

    def __init__(self, bag: Path, name: str, keep_ns: tuple[float, float] | None,
                 spill_ns: int | None,
                 validate: bool, envelope: bool, pairs: _StampPairs | None = None) -> None:
        self.bag, self.name = bag, name
        self.pairs = pairs
        self.keep_ns = keep_ns
        self.spill_ns = spill_ns
        self.spilled = False
        self.validate = validate
        self.count = 0
        self.first_stamp: int | None = None
        self.last_stamp: int | None = None
        self.steps: dict[int, list[int]] = {}  # step ns -> [count, first step index, stamp]
        self.bad_order: tuple[int, str, int, int] | None = None
        self.nonfinite: dict[tuple[str, int], tuple[int, float]] = {}
        self.no_gyro = True  # angular_velocity_covariance[0] == -1 everywhere
        self.kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self.raw: list[bytes] = []
        self._envelope = envelope
        self._env_carry = np.empty(0)
        self._env_block = 0
        self._env_best = (-1.0, 0)  # (mean |a_x| of the block, its first sample index)

    def add(self, data: bytes) -> None:
        self.raw.append(data)
        if len(self.raw) >= DECODE_CHUNK:
            self.flush()

    def add_rows(self, rows: np.ndarray) -> None:
        """A block of same-size payloads (the fast MCAP path), after any pending messages."""
        self.flush()
        decoded = _decode_imu_rows(rows)
        self._consume(*(decoded if decoded is not None else
                        _decode_imu(self.bag, self.name, [bytes(r) for r in rows])))

    def flush(self) -> None:
        if not self.raw:
            return
        decoded = _decode_imu(self.bag, self.name, self.raw)
        self.raw = []
        self._consume(*decoded)

    def _consume(self, stamps: np.ndarray, acc: np.ndarray, gyr: np.ndarray,
                 cov0: np.ndarray) -> None:
        i0 = self.count
        if self.first_stamp is None:
            self.first_stamp = int(stamps[0])
        if self.validate:
            self._check(i0, stamps, acc, gyr, cov0)
            if self.pairs is not None:
                self.pairs.push(self.name, stamps)
        if self.keep_ns is None:
            lo, hi = 0, stamps.size
        else:
            lo, hi = np.searchsorted(stamps, self.keep_ns)
        if hi > lo and not self.spilled:
            self.kept.append((stamps[lo:hi], acc[lo:hi], gyr[lo:hi]))
        self.count += stamps.size
        if (self.spill_ns is not None and not self.spilled
                and stamps[-1] - self.first_stamp > self.spill_ns):
            self.spilled, self.kept = True, []  # longer than the window: read it again later

    def _check(self, i0: int, stamps: np.ndarray, acc: np.ndarray, gyr: np.ndarray,
               cov0: np.ndarray) -> None:
        prev = self.last_stamp
        joined = stamps if prev is None else np.concatenate([[prev], stamps])
        base = i0 if prev is None else i0 - 1  # index of joined[0]
        steps = np.diff(joined)
        if self.bad_order is None and np.any(steps <= 0):
            j = int(np.flatnonzero(steps <= 0)[0])
            kind = "duplicate" if steps[j] == 0 else "non-increasing"
            self.bad_order = (base + j + 1, kind, int(joined[j + 1]), int(joined[j]))
        values, first, counts = np.unique(steps, return_index=True, return_counts=True)
        for v, f, c in zip(values.tolist(), first.tolist(), counts.tolist(), strict=True):
            entry = self.steps.get(v)
            if entry is None:
                self.steps[v] = [c, base + f, int(joined[f])]
            else:
                entry[0] += c
        self.last_stamp = int(stamps[-1])
        for fname, block in (("linear_acceleration", acc), ("angular_velocity", gyr)):
            bad = ~np.isfinite(block)
            if np.any(bad):
                for j in range(3):
                    if (fname, j) not in self.nonfinite and np.any(bad[:, j]):
                        k = int(np.flatnonzero(bad[:, j])[0])
                        self.nonfinite[(fname, j)] = (i0 + k, float(block[k, j]))
        self.no_gyro = self.no_gyro and bool(np.all(cov0 == -1.0))
        if self._envelope:
            self._track_envelope(i0, acc[:, 0], stamps)

    def _track_envelope(self, i0: int, ax: np.ndarray, stamps: np.ndarray) -> None:
        if not self._env_block:
            period = np.median(np.diff(stamps)) if stamps.size > 1 else 0.0
            rate = 1e9 / period if period > 0 else 10_000.0
            self._env_block = max(1, int(round(ENVELOPE_BLOCK_S * rate)))
        b = self._env_block
        x = np.concatenate([self._env_carry, np.nan_to_num(ax)])
        start = i0 - self._env_carry.size
        n = (x.size // b) * b
        if n:
            means = np.abs(x[:n].reshape(-1, b).mean(axis=1))
            j = int(np.argmax(means))
            if means[j] > self._env_best[0]:
                self._env_best = (float(means[j]), start + j * b)
        self._env_carry = x[n:]

    def envelope_peak_s(self) -> float:
        """Centre of the 10 ms block with the largest mean |a_x|, s after the first sample."""
        index = self._env_best[1] + self._env_block / 2
        period_ns = (self.last_stamp - self.first_stamp) / max(self.count - 1, 1)
        return float(index * period_ns / 1e9)

    def median_step(self) -> float:
        """The median of all stamp steps (as ``np.median`` of the whole list gives it)."""
        values = sorted(self.steps)
        total = sum(self.steps[v][0] for v in values)
        lo_pos, hi_pos = (total - 1) // 2, total // 2
        out, seen = [], 0
        for v in values:
            c = self.steps[v][0]
            for pos in (lo_pos, hi_pos):
                if seen <= pos < seen + c:
                    out.append(v)
            seen += c
        return (out[0] + out[-1]) / 2.0

    def kept_rows(self) -> int:
        return sum(p[0].size for p in self.kept)

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self.kept:
            return np.empty(0, np.int64), np.empty((0, 3)), np.empty((0, 3))
        parts = self.kept
        return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
                np.concatenate([p[2] for p in parts]))


class _StampPairs:
    """Imu 2 stamps against Imu 1 stamps at the same message index, as the two stream."""

    def __init__(self) -> None:
        self.pending: dict[str, list[np.ndarray]] = {IMU1: [], IMU2: []}
        self.worst = (0, 0)  # (|difference| ns, message index)
        self.compared = 0

    def push(self, topic: str, stamps: np.ndarray) -> None:
        self.pending[topic].append(stamps)
        a = np.concatenate(self.pending[IMU1]) if self.pending[IMU1] else np.empty(0, np.int64)
        b = np.concatenate(self.pending[IMU2]) if self.pending[IMU2] else np.empty(0, np.int64)
        n = min(a.size, b.size)
        if n:
            d = np.abs(b[:n] - a[:n])
            j = int(np.argmax(d))
            if d[j] > self.worst[0]:
                self.worst = (int(d[j]), self.compared + j)
            self.compared += n
        self.pending = {IMU1: [a[n:]], IMU2: [b[n:]]}


@dataclass
class _Scan:
    """What one pass over a bag found: connections, per-topic tracks, custom data."""

    bag: Path
    msgtypes: dict[str, str]
    imu: dict[str, _ImuTrack]
    speed_raw: list[bytes]
    custom: dict[str, str]
    pairs: _StampPairs

    @property
    def spilled(self) -> bool:
        return any(t.spilled for t in self.imu.values())

    def finish(self, params: str | Path | None) -> tuple[CrashParams, float]:
        """Every check of BAGS.md on what streamed by; the parameters and the sample rate."""
        bag = self.bag
        for topic, msgtype in EXPECTED_TYPES.items():
            if topic in self.msgtypes and self.msgtypes[topic] != msgtype:
                raise CrashInputError(f"{bag} {topic}", f"wrong message type "
                                      f"{self.msgtypes[topic]}, expected {msgtype}")
        if IMU1 not in self.msgtypes:
            raise CrashInputError(f"{bag} {IMU1}",
                                  "missing required topic (accelerometer 1 and gyro)")
        one = self.imu[IMU1]
        if not one.count:
            raise CrashInputError(f"{bag} {IMU1}", "required topic has no messages (empty bag?)")
        test_params = _resolve_params(bag, params, self.custom, bool(self.speed_raw))
        rate_hz = _check_time_base(bag, IMU1, one)
        two = self.imu.get(IMU2)
        if two is not None and two.count:
            if two.count != one.count:
                raise CrashInputError(f"{bag} {IMU2}", f"unequal channel lengths: {two.count} "
                                      f"samples, {IMU1} has {one.count}")
            worst, i = self.pairs.worst
            if worst > JITTER_TOLERANCE * 1e9 / rate_hz:
                raise CrashInputError(f"{bag} {IMU2}", f"stamps differ from {IMU1} by {worst} "
                                      f"ns at sample {i}: the two accelerometers must share "
                                      "one time base")
        if test_params.gyro_axes and one.no_gyro:
            warnings.warn(f"{bag} {IMU1}: angular_velocity_covariance[0] = -1 (no gyro) but "
                          f"gyro_axes = {list(test_params.gyro_axes)}; trusting the parameters",
                          stacklevel=3)
        for track in ([one] + ([two] if two is not None and two.count else [])):
            _check_finite(bag, track, "linear_acceleration", test_params.accel_axes, rate_hz)
            if track is one:
                _check_finite(bag, track, "angular_velocity", test_params.gyro_axes, rate_hz)
        return test_params, rate_hz

    def build(self, kept: _Scan, test_params: CrashParams, rate_hz: float,
              window: EventWindow | None) -> CrashTest:
        bag, one = self.bag, self.imu[IMU1]
        notes: list[str] = []
        stamps1, acc1, gyr1 = kept.imu[IMU1].arrays()
        acc2 = None
        two = kept.imu.get(IMU2)
        if two is not None and self.imu[IMU2].count:
            acc2 = _mask(two.arrays()[1], test_params.accel_axes)
        else:
            notes.append(f"{IMU2} absent: accelerometer 2 not available")
        t_s = (stamps1 - one.first_stamp) / 1e9
        if stamps1.size < one.count:
            notes.append(f"analysed the crash event: samples {int(round(t_s[0] * rate_hz))} to "
                         f"{int(round(t_s[-1] * rate_hz))} of {one.count} "
                         f"(t = {t_s[0]:.3f} .. {t_s[-1]:.3f} s of a "
                         f"{(one.last_stamp - one.first_stamp) / 1e9:.3f} s record; "
                         f"{window.describe() if window else ''})")
        speed_t = speed_v = None
        if self.speed_raw:
            s_stamps, speed_v = _decode_speed(bag, self.speed_raw)
            _check_increasing(bag, SPEED, s_stamps)
            if not np.all(np.isfinite(speed_v)):
                i = int(np.flatnonzero(~np.isfinite(speed_v))[0])
                raise CrashInputError(f"{bag} {SPEED}", f"non-finite twist.linear.x at message {i}")
            speed_t = (s_stamps - one.first_stamp) / 1e9
        return CrashTest(source=bag, params=test_params, sample_rate_hz=rate_hz, t_s=t_s,
                         start_stamp_ns=int(one.first_stamp),
                         accel1_mps2=_mask(acc1, test_params.accel_axes), accel2_mps2=acc2,
                         gyro_radps=_mask(gyr1, test_params.gyro_axes), speed_t_s=speed_t,
                         speed_mps=speed_v, warnings=tuple(notes),
                         record_n_samples=one.count)


def _scan(bag: Path, *, keep_ns: tuple[float, float] | None = None, spill_ns: int | None,
          validate: bool = True, log_range_ns: tuple[int, int] | None = None) -> _Scan:
    """One pass over the bag: validate (``validate``) and keep rows with stamps in
    ``keep_ns`` (all if None) until the record proves longer than ``spill_ns``."""
    if not bag.exists():
        raise CrashInputError(bag, "no such file or directory")
    scan = _Scan(bag=bag, msgtypes={}, imu={}, speed_raw=[], custom={}, pairs=_StampPairs())
    for kind, topic, value in _iter_raw(bag, scan.custom, log_range_ns):
        if kind == "connection":
            scan.msgtypes.setdefault(topic, value)
            if value == IMU_TYPE and topic in (IMU1, IMU2) and topic not in scan.imu:
                scan.imu[topic] = _ImuTrack(bag, topic, keep_ns, spill_ns, validate,
                                            envelope=topic == IMU1,
                                            pairs=scan.pairs if validate else None)
            continue
        if topic == SPEED and scan.msgtypes.get(SPEED) == SPEED_TYPE:
            scan.speed_raw += [bytes(r) for r in value] if kind == "rows" else [value]
        elif topic in scan.imu:
            track = scan.imu[topic]
            track.add_rows(value) if kind == "rows" else track.add(value)
    for track in scan.imu.values():
        track.flush()
    return scan


# --- storage --------------------------------------------------------------------------------

def _iter_raw(bag: Path, custom: dict[str, str], log_range_ns: tuple[int, int] | None = None
              ) -> Iterator[tuple[str, str, object]]:
    """``("connection", topic, msgtype)`` and ``("message", topic, cdr bytes)``, in log order.

    Only the contract topics are read. Any failure of a storage library on a bad file becomes
    one CrashInputError ("corrupt or unreadable bag"); ``custom`` receives the custom data.
    ``log_range_ns`` (start, stop) reads only messages logged in that span (indexed storage
    skips whole chunks).
    """
    if bag.is_dir():
        if not (bag / "metadata.yaml").is_file():
            raise CrashInputError(bag, "not a rosbag2 directory: no metadata.yaml")
        source = _raw_rosbag2(bag, custom, log_range_ns)
    elif bag.suffix == ".mcap":
        source = _raw_bare_mcap(bag, custom, log_range_ns)
    else:
        raise CrashInputError(bag, "not a rosbag2 directory or .mcap file")
    try:
        yield from source
    except CrashInputError:
        raise
    except Exception as err:  # noqa: BLE001 - any failure of a storage library = unreadable file
        detail = " ".join(str(err).split()) or type(err).__name__
        raise CrashInputError(bag, f"corrupt or unreadable bag ({detail[:200]})") from None


def _raw_rosbag2(bag: Path, custom: dict[str, str], log_range_ns: tuple[int, int] | None
                 ) -> Iterator[tuple[str, str, object]]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    custom.update(_custom_data(bag))
    storage = _single_mcap_file(bag)
    fast = iter_blocks(storage, set(EXPECTED_TYPES), log_range_ns) if storage else None
    if fast is not None:
        yield from fast
        return
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_KILTED)) as reader:
        wanted = [c for c in reader.connections if c.topic in EXPECTED_TYPES]
        for conn in wanted:
            yield "connection", conn.topic, conn.msgtype
        if wanted:
            start, stop = log_range_ns or (None, None)
            for conn, _, raw in reader.messages(connections=wanted, start=start, stop=stop):
                yield "message", conn.topic, bytes(raw)


def _single_mcap_file(bag: Path) -> Path | None:
    """The storage file of a one-file MCAP rosbag2 (the fast path's case), else None."""
    meta = yaml.safe_load((bag / "metadata.yaml").read_text(encoding="utf-8"))
    info = meta.get("rosbag2_bagfile_information", {}) if isinstance(meta, dict) else {}
    files = info.get("relative_file_paths") or []
    if info.get("storage_identifier") != "mcap" or len(files) != 1:
        return None
    path = bag / Path(str(files[0])).name
    return path if path.is_file() else None


def _custom_data(bag: Path) -> dict[str, str]:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text(encoding="utf-8"))
    info = meta.get("rosbag2_bagfile_information", {}) if isinstance(meta, dict) else {}
    custom = info.get("custom_data") or {}
    return {str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {}


def _raw_bare_mcap(bag: Path, custom: dict[str, str], log_range_ns: tuple[int, int] | None
                   ) -> Iterator[tuple[str, str, object]]:
    from mcap.reader import make_reader

    seen: set[int] = set()
    with bag.open("rb") as stream:
        reader = make_reader(stream)
        for record in reader.iter_metadata():
            if record.name == "crash_pipeline":
                custom.update(record.metadata)
    fast = iter_blocks(bag, set(EXPECTED_TYPES), log_range_ns)
    if fast is not None:
        yield from fast
        return
    with bag.open("rb") as stream:
        reader = make_reader(stream)
        start, stop = log_range_ns or (None, None)
        for schema, channel, message in reader.iter_messages(start_time=start, end_time=stop):
            if channel.topic not in EXPECTED_TYPES:
                continue
            if channel.id not in seen:
                if (schema is None or schema.encoding != "ros2msg"
                        or channel.message_encoding != "cdr"):
                    raise CrashInputError(f"{bag} {channel.topic}", "not a ROS 2 channel "
                                          "(expected ros2msg schema, cdr encoding)")
                seen.add(channel.id)
                yield "connection", channel.topic, schema.name
            yield "message", channel.topic, bytes(message.data)


def _resolve_params(bag: Path, params: str | Path | None, custom: dict[str, str],
                    speed_present: bool) -> CrashParams:
    default_id = bag.stem if bag.suffix == ".mcap" else bag.name
    if params is not None:
        return load_params_file(Path(params), default_test_id=default_id,
                                speed_topic_present=speed_present)
    for candidate in default_params_path(bag):
        if candidate.is_file():
            return load_params_file(candidate, default_test_id=default_id,
                                    speed_topic_present=speed_present)
    if PARAMS_CUSTOM_KEY in custom:
        return parse_params_yaml(custom[PARAMS_CUSTOM_KEY], source=f"{bag} (embedded parameters)",
                                 default_test_id=default_id, speed_topic_present=speed_present)
    looked = default_params_path(bag)[0]
    raise CrashInputError(bag, f"no parameters: give --params, or put {looked.name} beside the "
                               "bag (BAGS.md)")


# --- decoding ---------------------------------------------------------------------------------

# sensor_msgs/Imu after the header: orientation (4), its covariance (9), angular_velocity (3),
# its covariance (9), linear_acceleration (3), its covariance (9): 37 float64.
_IMU_DOUBLES = 37
_ANGVEL, _ANGCOV, _LINACC = 13, 16, 25


def _decode_imu(bag: Path, topic: str, raws: list[bytes]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stamps (ns), linear acceleration, angular velocity and angular_velocity_covariance[0]."""
    fast = _decode_imu_fast(raws)
    if fast is not None:
        return fast
    return _decode_imu_typestore(bag, topic, raws)


def _decode_imu_fast(raws: list[bytes]
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """Vectorised CDR decoding when every message has the same layout (the usual case).

    A recorded test has one frame_id, so every Imu message has the same size and field offsets;
    reading them as one 2-D buffer is ~50x faster than deserialising 33,000 messages one by one.
    Returns None (use the general path) for anything unusual.
    """
    size = len(raws[0])
    if size < 16 or any(len(r) != size for r in raws):
        return None
    return _decode_imu_rows(np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws),
                                                                                  size))


def _decode_imu_rows(buf: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`_decode_imu_fast` on an ``(n, size)`` uint8 array of CDR payloads."""
    if buf.ndim != 2 or buf.shape[1] < 16:
        return None
    if not (np.all(buf[:, 0] == 0) and np.all(buf[:, 1] == 1)):  # CDR little-endian only
        return None
    body = buf[:, 4:]
    strlen = body[:, 8:12].copy().view("<u4")[:, 0]
    if np.any(strlen != strlen[0]):
        return None
    offset = 12 + int(strlen[0])
    offset += (-offset) % 8
    if offset + 8 * _IMU_DOUBLES != body.shape[1]:
        return None
    sec = body[:, 0:4].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = body[:, 4:8].copy().view("<u4")[:, 0].astype(np.int64)
    doubles = body[:, offset:].copy().view("<f8")
    return (sec * 1_000_000_000 + nsec, doubles[:, _LINACC:_LINACC + 3].copy(),
            doubles[:, _ANGVEL:_ANGVEL + 3].copy(), doubles[:, _ANGCOV].copy())


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_KILTED)


def _deserialize_all(bag: Path, topic: str, raws: list[bytes], msgtype: str) -> Iterator[object]:
    store = _typestore()
    for i, raw in enumerate(raws):
        try:
            yield store.deserialize_cdr(raw, msgtype)
        except Exception as err:  # noqa: BLE001 - a malformed payload is bad input
            raise CrashInputError(f"{bag} {topic}",
                                  f"message {i} cannot be decoded as {msgtype} ({err})") from None


def _decode_imu_typestore(bag: Path, topic: str, raws: list[bytes]
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    n = len(raws)
    stamps = np.empty(n, dtype=np.int64)
    acc = np.empty((n, 3))
    gyr = np.empty((n, 3))
    cov0 = np.empty(n)
    for i, msg in enumerate(_deserialize_all(bag, topic, raws, IMU_TYPE)):
        stamps[i] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        la, av = msg.linear_acceleration, msg.angular_velocity
        acc[i] = (la.x, la.y, la.z)
        gyr[i] = (av.x, av.y, av.z)
        cov0[i] = msg.angular_velocity_covariance[0]
    return stamps, acc, gyr, cov0


def _decode_speed(bag: Path, raws: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
    n = len(raws)
    stamps = np.empty(n, dtype=np.int64)
    speed = np.empty(n)
    for i, msg in enumerate(_deserialize_all(bag, SPEED, raws, SPEED_TYPE)):
        stamps[i] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        speed[i] = msg.twist.linear.x
    return stamps, speed


# --- validation -------------------------------------------------------------------------------

def _check_increasing(bag: Path, topic: str, stamps: np.ndarray) -> np.ndarray:
    steps = np.diff(stamps)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        kind = "duplicate" if steps[bad[0]] == 0 else "non-increasing"
        raise CrashInputError(f"{bag} {topic}", f"{kind} header.stamp at message {i} "
                              f"({stamps[i]} ns after {stamps[i - 1]} ns)")
    return steps


def _check_time_base(bag: Path, topic: str, track: _ImuTrack) -> float:
    """The sample rate; refuses too few samples, disorder, jitter and gaps (dropped samples)."""
    if track.count < MIN_SAMPLES:
        raise CrashInputError(f"{bag} {topic}", f"too few samples: {track.count} "
                              f"(at least {MIN_SAMPLES} needed)")
    if track.bad_order is not None:
        i, kind, stamp, before = track.bad_order
        raise CrashInputError(f"{bag} {topic}", f"{kind} header.stamp at message {i} "
                              f"({stamp} ns after {before} ns)")
    period = track.median_step()
    # the worst step, and the first place it occurs (as argmax over the whole list finds it)
    worst = max(track.steps, key=lambda v: (abs(v - period), -track.steps[v][1]))
    deviation = abs(worst - period) / period
    if deviation > JITTER_TOLERANCE:
        t_at = (track.steps[worst][2] - track.first_stamp) / 1e9
        ratio = worst / period
        if ratio > 1.5:
            what = (f"gap of {round(ratio) - 1} sample(s) (dropped samples?) after "
                    f"t = {t_at:.6f} s")
        else:
            what = (f"sample-clock jitter {100 * deviation:.1f} % of the period at "
                    f"t = {t_at:.6f} s exceeds the {100 * JITTER_TOLERANCE:g} % tolerance")
        raise CrashInputError(f"{bag} {topic}", what)
    duration_s = (track.last_stamp - track.first_stamp) / 1e9
    return float((track.count - 1) / duration_s)


def _check_finite(bag: Path, track: _ImuTrack, field: str, axes: tuple[str, ...],
                  rate_hz: float) -> None:
    """Measured axes must be finite (unmeasured ones are NaN anyway: never analysed)."""
    bad = [(track.nonfinite[(field, j)], axis) for j, axis in enumerate("xyz")
           if axis in axes and (field, j) in track.nonfinite]
    if bad:
        (i, value), axis = min(bad)
        raise CrashInputError(f"{bag} {track.name}", f"non-finite {field}.{axis} ({value!r}) "
                              f"at message {i}, t = {i / rate_hz:.6f} s")


def _mask(data: np.ndarray, axes: tuple[str, ...]) -> np.ndarray:
    """NaN for unmeasured axes, so that nothing analyses them as data by accident."""
    out = np.full_like(data, np.nan)
    for j, axis in enumerate("xyz"):
        if axis in axes:
            out[:, j] = data[:, j]
    return out
