"""read_test against docs/bag_format.md: good bags of every accepted form, and every bad input.

Bags here are written two ways: by the project's writer, and by plain ``rosbags`` message by
message (as another tool would), so the reader is not only checked against itself.
"""

from __future__ import annotations

import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from crash_pipeline import CrashInputError, read_test
from crash_pipeline.cli import main
from crash_pipeline.io.bag_writer import write_test_bag
from crash_pipeline.io.params import CrashParams

STORE = get_typestore(Stores.ROS2_KILTED)
T0_NS = 1_650_000_000_123_000_000
N = 400
PERIOD_NS = 100_000  # 10 kHz

PARAMS_YAML = """/**:
  ros__parameters:
    test_id: "unit"
    vehicle_mass_kg: 873.0
    impact_speed_mps: 9.833
    gyro_axes: ["z"]
"""


def _imu(stamp_ns: int, acc, gyro=None, frame="imu1"):
    T = STORE.types
    cov = np.zeros(9)
    ocov = cov.copy()
    ocov[0] = -1.0
    gcov = cov.copy()
    if gyro is None:
        gcov[0] = -1.0
        gyro = (0.0, 0.0, 0.0)
    return T["sensor_msgs/msg/Imu"](
        header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
            frame_id=frame),
        orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=ocov,
        angular_velocity=T["geometry_msgs/msg/Vector3"](x=gyro[0], y=gyro[1], z=gyro[2]),
        angular_velocity_covariance=gcov,
        linear_acceleration=T["geometry_msgs/msg/Vector3"](x=acc[0], y=acc[1], z=acc[2]),
        linear_acceleration_covariance=cov.copy())


def signals(n=N):
    t = np.arange(n) / 10_000.0
    acc = np.stack([-50.0 * np.sin(np.pi * t / t[-1]), 3.0 * np.cos(t * 40), 0.1 * t], axis=1)
    gyro = np.stack([np.zeros(n), np.zeros(n), 0.2 * t], axis=1)
    return acc, gyro


def plain_rosbags_bag(path: Path, *, stamps=None, log_times=None, acc=None, gyro=None, n2=None,
                      imu1_type="sensor_msgs/msg/Imu", skip=(), speed=False,
                      storage=StoragePlugin.MCAP, params_text: str | None = PARAMS_YAML) -> Path:
    """A docs/bag_format.md bag written with plain rosbags, message by message."""
    acc0, gyro0 = signals()
    acc = acc0 if acc is None else acc
    gyro = gyro0 if gyro is None else gyro
    stamps = T0_NS + PERIOD_NS * np.arange(len(acc)) if stamps is None else stamps
    log_times = stamps if log_times is None else log_times
    with Writer(path, version=9, storage_plugin=storage) as w:
        if "/crash/imu1" not in skip:
            c1 = w.add_connection("/crash/imu1", imu1_type, typestore=STORE)
            for i, s in enumerate(stamps):
                if imu1_type == "sensor_msgs/msg/Imu":
                    msg = _imu(int(s), acc[i], gyro[i])
                else:
                    msg = STORE.types[imu1_type](data=float(acc[i][0]))
                w.write(c1, int(log_times[i]), STORE.serialize_cdr(msg, imu1_type))
        if "/crash/imu2" not in skip:
            c2 = w.add_connection("/crash/imu2", "sensor_msgs/msg/Imu", typestore=STORE)
            for i, s in enumerate(stamps[: n2 or len(stamps)]):
                msg = _imu(int(s), acc[i] * 1.01, None, "imu2")
                w.write(c2, int(s), STORE.serialize_cdr(msg, "sensor_msgs/msg/Imu"))
        c3 = w.add_connection("/extra/unknown", "std_msgs/msg/String", typestore=STORE)
        w.write(c3, int(stamps[0]), STORE.serialize_cdr(STORE.types["std_msgs/msg/String"](
            data="extra topics are ignored"), "std_msgs/msg/String"))
        if speed:
            T = STORE.types
            c4 = w.add_connection("/crash/speed", "geometry_msgs/msg/TwistStamped",
                                  typestore=STORE)
            for s in stamps[:50:5]:
                s = int(s)
                msg = T["geometry_msgs/msg/TwistStamped"](
                    header=T["std_msgs/msg/Header"](
                        stamp=T["builtin_interfaces/msg/Time"](sec=s // 10**9,
                                                               nanosec=s % 10**9),
                        frame_id="speed"),
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=T["geometry_msgs/msg/Vector3"](x=9.5, y=0.0, z=0.0),
                        angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)))
                w.write(c4, s, STORE.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped"))
    if params_text is not None:
        path.with_name(path.name + ".params.yaml").write_text(params_text)
    return path


@pytest.fixture(scope="module")
def good_bag(tmp_path_factory) -> Path:
    return plain_rosbags_bag(tmp_path_factory.mktemp("good") / "plain")


# --- good input -------------------------------------------------------------------------------

def test_reads_plain_rosbags_bag(good_bag):
    acc, gyro = signals()
    test = read_test(good_bag)
    assert test.test_id == "unit" and test.n_samples == N
    assert test.sample_rate_hz == pytest.approx(10_000.0, rel=1e-12)
    assert test.start_stamp_ns == T0_NS
    np.testing.assert_array_equal(test.accel1_mps2, acc)
    np.testing.assert_array_equal(test.accel2_mps2, acc * 1.01)
    np.testing.assert_array_equal(test.gyro("z"), gyro[:, 2])
    assert np.isnan(test.gyro_radps[:, :2]).all(), "unmeasured gyro axes must not look like data"
    with pytest.raises(LookupError, match="gyro axis 'x' was not measured"):
        test.gyro("x")
    assert test.impact_speed_mps() == 9.833


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_project_writer_round_trip(tmp_path, storage):
    acc, gyro = signals(1000)
    stamps = T0_NS + PERIOD_NS * np.arange(1000)
    params = CrashParams(test_id="w", vehicle_mass_kg=900.0, impact_speed_mps=10.0,
                        accel_axes=("x", "y"), gyro_axes=())
    path = write_test_bag(tmp_path / "w", stamps_ns=stamps, accel1_mps2=acc,
                          accel2_mps2=acc + 1.0, gyro_radps=None, params=params, storage=storage)
    test = read_test(path)
    np.testing.assert_array_equal(test.accel("x"), acc[:, 0])
    np.testing.assert_array_equal(test.accel("y", sensor=2), acc[:, 1] + 1.0)
    assert np.isnan(test.accel1_mps2[:, 2]).all() and np.isnan(test.gyro_radps).all()
    assert test.params == params


def test_fast_and_general_decoders_agree(good_bag):
    from crash_pipeline.io.bag_reader import IMU1
    from crash_pipeline.io.bag_storage import iter_raw
    from crash_pipeline.io.imu_decode import decode_imu_fast, decode_imu_typestore

    raws = []
    for kind, topic, data in iter_raw(good_bag, {}):
        if topic == IMU1 and kind == "message":
            raws.append(data)
        elif topic == IMU1 and kind == "rows":
            raws += [bytes(r) for r in data]
    fast = decode_imu_fast(raws)
    slow = decode_imu_typestore(good_bag, IMU1, raws)
    assert fast is not None
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a, b)


def _twist(stamp_ns: int, vx: float, frame: str) -> bytes:
    T = STORE.types
    msg = T["geometry_msgs/msg/TwistStamped"](
        header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                   nanosec=stamp_ns % 10**9),
            frame_id=frame),
        twist=T["geometry_msgs/msg/Twist"](
            linear=T["geometry_msgs/msg/Vector3"](x=vx, y=-1.0, z=2.0),
            angular=T["geometry_msgs/msg/Vector3"](x=3.0, y=4.0, z=5.0)))
    return bytes(STORE.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped"))


@pytest.mark.parametrize("frames", [["speed"] * 7, ["a", "speed", "s", "", "long_frame", "b",
                                                   "sp"]])
def test_speed_decoding_equals_the_typestore(frames):
    """The numpy path for same-layout TwistStamped messages (and the fallback for mixed
    frame_ids) give what rosbags' deserialiser gives, message by message."""
    from crash_pipeline.io.imu_decode import decode_speed

    stamps = [T0_NS + 1_234_567 * i for i in range(len(frames))]
    speeds = [9.5 - 0.37 * i for i in range(len(frames))]
    raws = [_twist(s, v, f) for s, v, f in zip(stamps, speeds, frames, strict=True)]
    got_t, got_v = decode_speed(Path("x"), raws)
    want = [STORE.deserialize_cdr(r, "geometry_msgs/msg/TwistStamped") for r in raws]
    np.testing.assert_array_equal(
        got_t, [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in want])
    np.testing.assert_array_equal(got_v, [m.twist.linear.x for m in want])
    assert got_t.dtype == np.int64 and got_v.dtype == np.float64


@pytest.mark.parametrize("bag", ["pole_35kmh", "oblique_104kmh_20deg"])
def test_block_reader_equals_the_general_reader(bag, monkeypatch):
    """The MCAP block path gives the very record rosbags' message-by-message reader gives."""
    from crash_pipeline.io import bag_storage

    path = Path(__file__).resolve().parents[2] / "bags" / bag
    assert "rows" in {kind for kind, _, _ in bag_storage.iter_raw(path, {})}  # block path taken
    fast = read_test(path)
    monkeypatch.setattr(bag_storage, "iter_blocks", lambda *a: None)
    assert "rows" not in {kind for kind, _, _ in bag_storage.iter_raw(path, {})}
    general = read_test(path)
    for name in ("t_s", "accel1_mps2", "accel2_mps2", "gyro_radps", "speed_t_s", "speed_mps"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(general, name))
    assert fast.params == general.params and fast.sample_rate_hz == general.sample_rate_hz


def test_bare_mcap_and_embedded_params(tmp_path):
    acc, gyro = signals(500)
    stamps = T0_NS + PERIOD_NS * np.arange(500)
    params = CrashParams(test_id="emb", vehicle_mass_kg=1000.0, impact_speed_mps=8.0)
    path = write_test_bag(tmp_path / "emb", stamps_ns=stamps, accel1_mps2=acc, accel2_mps2=acc,
                          gyro_radps=gyro, params=params)
    path.with_name("emb.params.yaml").unlink()
    assert read_test(path).params == params  # from metadata.yaml custom data
    bare = tmp_path / "bare.mcap"
    shutil.copy(next(path.glob("*.mcap")), bare)
    (tmp_path / "bare.mcap.params.yaml").write_text(PARAMS_YAML)
    test = read_test(bare)
    np.testing.assert_array_equal(test.accel1_mps2, acc)
    assert test.test_id == "unit"


def test_speed_topic_replaces_speed_parameter(tmp_path):
    text = PARAMS_YAML.replace("    impact_speed_mps: 9.833\n", "")
    path = plain_rosbags_bag(tmp_path / "spd", speed=True, params_text=text)
    test = read_test(path)
    assert test.params.impact_speed_mps is None
    assert test.impact_speed_mps(contact_time_s=0.01) == pytest.approx(9.5)


def test_unknown_parameter_warns_but_reads(tmp_path, good_bag):
    p = tmp_path / "p.yaml"
    p.write_text(PARAMS_YAML + "    colour: red\n")
    with pytest.warns(UserWarning, match="unknown parameter.*colour"):
        read_test(good_bag, params=p)


# --- bad input: every case exits 2 from the CLI with one line naming what and where ------------

def _bad_cases(tmp: Path) -> list[tuple[str, list[str], str]]:
    cases: list[tuple[str, list[str], str]] = []

    def case(name, path, fragment, params=None):
        argv = [str(path)] + (["--params", str(params)] if params else [])
        cases.append((name, argv, fragment))

    case("missing path", tmp / "nope", "nope: no such file or directory")
    (tmp / "nometa").mkdir()
    (tmp / "nometa" / "x.mcap").write_bytes(b"")
    case("no metadata.yaml", tmp / "nometa", "no metadata.yaml")
    (tmp / "notes.txt").write_text("hello")
    case("not a bag", tmp / "notes.txt", "not a rosbag2 directory or .mcap file")

    corrupt = plain_rosbags_bag(tmp / "corrupt")
    f = next(corrupt.glob("*.mcap"))
    data = bytearray(f.read_bytes())
    data[len(data) // 3: len(data) // 3 + 400] = b"\xff" * 400
    f.write_bytes(bytes(data))
    case("corrupt mcap", corrupt, "corrupt or unreadable bag")

    trunc = plain_rosbags_bag(tmp / "trunc")
    f = next(trunc.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    case("truncated mcap", trunc, "corrupt or unreadable bag")

    sq = plain_rosbags_bag(tmp / "sq", storage=StoragePlugin.SQLITE3)
    f = next(sq.glob("*.db3"))
    f.write_bytes(f.read_bytes()[:1000])
    case("truncated sqlite3", sq, "corrupt or unreadable bag")

    sq3 = plain_rosbags_bag(tmp / "sq3", storage=StoragePlugin.SQLITE3)
    f = next(sq3.glob("*.db3"))
    data = bytearray(f.read_bytes())
    data[100:len(data) - 100] = bytes(b ^ 0x5A for b in data[100:len(data) - 100])
    f.write_bytes(bytes(data))
    case("corrupt sqlite3", sq3, "corrupt or unreadable bag")

    sq2 = plain_rosbags_bag(tmp / "sq2", storage=StoragePlugin.SQLITE3)
    with sqlite3.connect(next(sq2.glob("*.db3"))) as db:
        db.execute("DROP TABLE messages")
    case("sqlite3 without messages table", sq2, "corrupt or unreadable bag")

    case("missing topic", plain_rosbags_bag(tmp / "notopic", skip=("/crash/imu1",)),
         "/crash/imu1: missing required topic")
    case("wrong type", plain_rosbags_bag(tmp / "wrongtype", imu1_type="std_msgs/msg/Float64"),
         "/crash/imu1: wrong message type std_msgs/msg/Float64")

    empty = tmp / "empty"
    with Writer(empty, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        w.add_connection("/crash/imu1", "sensor_msgs/msg/Imu", typestore=STORE)
        w.add_connection("/crash/imu2", "sensor_msgs/msg/Imu", typestore=STORE)
    empty.with_name("empty.params.yaml").write_text(PARAMS_YAML)
    case("empty bag", empty, "/crash/imu1: required topic has no messages (empty bag?)")

    good = plain_rosbags_bag(tmp / "good")

    def params_case(name, text, fragment):
        p = tmp / f"{name.replace(' ', '_')}.yaml"
        p.write_text(text)
        case(name, good, f"{p.name}: {fragment}", params=p)

    params_case("missing mass", PARAMS_YAML.replace("    vehicle_mass_kg: 873.0\n", ""),
                "missing required parameter 'vehicle_mass_kg'")
    params_case("missing speed", PARAMS_YAML.replace("    impact_speed_mps: 9.833\n", ""),
                "missing required parameter 'impact_speed_mps'")
    params_case("malformed yaml", PARAMS_YAML + "  bad: [unclosed\n", "malformed YAML")
    params_case("mass wrong type", PARAMS_YAML.replace("873.0", '"heavy"'),
                "parameter 'vehicle_mass_kg' must be a number")
    params_case("negative mass", PARAMS_YAML.replace("873.0", "-873.0"),
                "parameter 'vehicle_mass_kg' = -873 is not a plausible vehicle mass")
    params_case("impossible speed", PARAMS_YAML.replace("9.833", "983.3"),
                "parameter 'impact_speed_mps' = 983.3 is not a plausible impact speed")
    params_case("bad axes", PARAMS_YAML.replace('["z"]', '["yaw"]'),
                "parameter 'gyro_axes' must be a list drawn from")
    params_case("no ros__parameters", "test: 1\n", "no '/**: ros__parameters:' section")
    params_case("negative yaw inertia", PARAMS_YAML + "    yaw_inertia_kgm2: -1450.0\n",
                "parameter 'yaw_inertia_kgm2' = -1450 must be > 0")
    params_case("nan vehicle length", PARAMS_YAML + "    vehicle_length_m: .nan\n",
                "parameter 'vehicle_length_m' must be finite")
    params_case("width wrong type", PARAMS_YAML + '    vehicle_width_m: "wide"\n',
                "parameter 'vehicle_width_m' must be a number")
    case("params file missing", good, "absent.yaml: parameters file not found",
         params=tmp / "absent.yaml")
    nop = plain_rosbags_bag(tmp / "noparams", params_text=None)
    case("no params at all", nop, "no parameters: give --params")

    acc, gyro = signals()
    nan = acc.copy()
    nan[123, 0] = np.nan
    case("nan sample", plain_rosbags_bag(tmp / "nan", acc=nan),
         "non-finite linear_acceleration.x (nan) at message 123")
    inf = gyro.copy()
    inf[7, 2] = np.inf
    case("inf gyro", plain_rosbags_bag(tmp / "inf", gyro=inf),
         "non-finite angular_velocity.z (inf) at message 7")

    stamps = T0_NS + PERIOD_NS * np.arange(N)
    back = stamps.copy()
    back[200] = back[198]
    # header.stamp going back while the log time goes on (docs/bag_format.md wants them equal)
    case("non-increasing stamps", plain_rosbags_bag(tmp / "back", stamps=back, log_times=stamps),
         "/crash/imu1: non-increasing header.stamp at message 200")
    dup = stamps.copy()
    dup[50] = dup[49]
    case("duplicate stamps", plain_rosbags_bag(tmp / "dup", stamps=dup),
         "/crash/imu1: duplicate header.stamp at message 50")
    jit = stamps.copy()
    jit[300] += 5_000  # 5 % of the period
    case("jitter", plain_rosbags_bag(tmp / "jit", stamps=jit), "sample-clock jitter 5.0 %")
    gap = np.concatenate([stamps[:250], stamps[253:] + 0])
    case("gap", plain_rosbags_bag(tmp / "gap", stamps=gap, acc=acc[: len(gap)],
                                  gyro=gyro[: len(gap)]),
         "gap of 3 sample(s) (dropped samples?) after t = 0.024900 s")
    short = stamps[:40]
    case("too few samples", plain_rosbags_bag(tmp / "short", stamps=short, acc=acc[:40],
                                              gyro=gyro[:40]),
         "too few samples: 40 (at least 100 needed)")
    case("unequal lengths", plain_rosbags_bag(tmp / "unequal", n2=N - 10),
         "/crash/imu2: unequal channel lengths: 390 samples, /crash/imu1 has 400")
    return cases


@pytest.fixture(scope="module")
def bad_cases(tmp_path_factory):
    return {name: (argv, frag) for name, argv, frag in _bad_cases(tmp_path_factory.mktemp("bad"))}


BAD_NAMES = [
    "missing path", "no metadata.yaml", "not a bag", "corrupt mcap", "truncated mcap",
    "empty bag", "truncated sqlite3", "corrupt sqlite3", "sqlite3 without messages table",
    "missing topic", "wrong type",
    "missing mass", "missing speed", "malformed yaml", "mass wrong type", "negative mass",
    "impossible speed", "bad axes", "no ros__parameters", "negative yaw inertia",
    "nan vehicle length", "width wrong type", "params file missing",
    "no params at all", "nan sample", "inf gyro", "non-increasing stamps", "duplicate stamps",
    "jitter", "gap", "too few samples", "unequal lengths",
]


def test_bad_case_list_is_complete(bad_cases):
    assert sorted(bad_cases) == sorted(BAD_NAMES)


@pytest.mark.parametrize("name", BAD_NAMES)
def test_bad_input_read_test_raises_the_one_error(name, bad_cases):
    argv, fragment = bad_cases[name]
    with pytest.raises(CrashInputError) as err:
        read_test(argv[0], params=argv[2] if len(argv) > 2 else None)
    assert fragment in str(err.value)


@pytest.mark.parametrize("command", ["info", "analyze", "diagnose", "replay"])
@pytest.mark.parametrize("name", BAD_NAMES)
def test_bad_input_one_line_exit_2(name, command, bad_cases, capsys, tmp_path):
    """Every command: exit 2, one line naming what and where, no traceback, no output."""
    argv, fragment = bad_cases[name]
    out = tmp_path / "out"
    extra = [] if command == "info" else ["--out", str(out)]
    capsys.readouterr()
    assert main([command, *argv, *extra]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("crash-pipeline: error: ") and fragment in lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert not out.exists() or not any(out.iterdir())  # nothing that looks like a result


def test_console_script_exit_status_and_no_traceback(bad_cases):
    argv, fragment = bad_cases["nan sample"]
    exe = Path(sys.executable).with_name("crash-pipeline")
    proc = subprocess.run([str(exe), "info", *argv], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert fragment in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
