"""Write a crash test in the bag format: a rosbag2 (MCAP or sqlite3) plus a parameters file.

Used by the synthetic bench and the importers. Output appears atomically: the bag is written
in a temporary folder next to the target and moved into place only when complete, so a failed
run never leaves a bag that looks whole.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from crash_pipeline.errors import CrashInputError
from crash_pipeline.io.bag_contract import (
    IMU1,
    IMU2,
    IMU_TYPE,
    PARAMS_CUSTOM_KEY,
    SPEED,
    SPEED_TYPE,
)
from crash_pipeline.io.mcap_batch_writer import write_fixed_size
from crash_pipeline.io.params import CrashParams, dump_params_yaml


def imu_cdr(stamps_ns: np.ndarray, accel_mps2: np.ndarray, gyro_radps: np.ndarray | None,
            frame_id: str) -> np.ndarray:
    """Serialise ``sensor_msgs/msg/Imu`` messages to CDR (little endian), vectorised: one
    ``uint8`` row per message (all have the same size).

    Orientation is absent (``orientation_covariance[0] = -1``, REP-145), and so is the gyro when
    ``gyro_radps`` is None (``angular_velocity_covariance[0] = -1``). The layout is the one
    rosbags and rclpy produce (checked in the tests against ``rosbags`` deserialisation).
    """
    n = len(stamps_ns)
    name = frame_id.encode() + b"\0"
    head = 12 + len(name)
    pad = (-head) % 8
    doubles = np.zeros((n, 37))
    doubles[:, 4] = -1.0  # orientation_covariance[0]: no orientation
    if gyro_radps is None:
        doubles[:, 16] = -1.0  # angular_velocity_covariance[0]: no gyro
    else:
        doubles[:, 13:16] = gyro_radps
    doubles[:, 25:28] = accel_mps2
    stamps_ns = np.asarray(stamps_ns, dtype=np.int64)
    fixed = np.zeros((n, 12), dtype=np.uint8)
    fixed[:, 0:4] = (stamps_ns // 1_000_000_000).astype("<i4").view(np.uint8).reshape(n, 4)
    fixed[:, 4:8] = (stamps_ns % 1_000_000_000).astype("<u4").view(np.uint8).reshape(n, 4)
    fixed[:, 8:12] = np.frombuffer(np.uint32(len(name)).astype("<u4").tobytes(), np.uint8)
    text = np.tile(np.frombuffer(name + b"\0" * pad, dtype=np.uint8), (n, 1))
    body = np.hstack([fixed, text, doubles.astype("<f8").view(np.uint8).reshape(n, 37 * 8)])
    enc = np.tile(np.array([0, 1, 0, 0], dtype=np.uint8), (n, 1))
    return np.hstack([enc, body])


def write_test_bag(path: str | Path, *, stamps_ns: np.ndarray, accel1_mps2: np.ndarray,
                   accel2_mps2: np.ndarray | None, gyro_radps: np.ndarray | None,
                   params: CrashParams, speed_stamps_ns: np.ndarray | None = None,
                   speed_mps: np.ndarray | None = None, storage: str = "mcap",
                   compress: bool = True, custom: dict[str, str] | None = None,
                   embed_params: bool = True, overwrite: bool = False) -> Path:
    """Write a test per the bag format to the rosbag2 directory ``path`` and ``path.params.yaml``.

    Args:
        stamps_ns: absolute sample stamps (header.stamp = log time).
        accel1_mps2, accel2_mps2: ``(N, 3)`` body-frame accelerations (REP-103, m/s²).
        gyro_radps: ``(N, 3)`` angular rates or None when the test has no gyro.
        storage: ``"mcap"`` (zstd chunk compression when ``compress``) or ``"sqlite3"``.
        custom: extra ``metadata.yaml`` custom data (e.g. the synthetic label).
        embed_params: also store the parameters YAML in the bag's custom data.
    """
    from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if path.exists():
        if not overwrite:
            raise CrashInputError(path, "exists already (give --force to overwrite)")
    store = get_typestore(Stores.ROS2_KILTED)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_parent = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    try:
        tmp = tmp_parent / path.name
        writer = Writer(tmp, version=9, storage_plugin=plugin)
        if compress and storage == "mcap":
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for key, value in (custom or {}).items():
            writer.set_custom_data(key, value)
        params_yaml = dump_params_yaml(params)
        if embed_params:
            writer.set_custom_data(PARAMS_CUSTOM_KEY, params_yaml)
        with writer:
            streams = [(IMU1, imu_cdr(stamps_ns, accel1_mps2, gyro_radps, "imu1"))]
            if accel2_mps2 is not None:
                streams.append((IMU2, imu_cdr(stamps_ns, accel2_mps2, None, "imu2")))
            for topic, rows in streams:
                conn = writer.add_connection(topic, IMU_TYPE, typestore=store)
                write_fixed_size(writer, conn, stamps_ns, rows)
            if speed_mps is not None and speed_stamps_ns is not None:
                conn = writer.add_connection(SPEED, SPEED_TYPE, typestore=store)
                twist = store.types[SPEED_TYPE]
                header = store.types["std_msgs/msg/Header"]
                stamp_t = store.types["builtin_interfaces/msg/Time"]
                vec = store.types["geometry_msgs/msg/Vector3"]
                tw = store.types["geometry_msgs/msg/Twist"]
                for stamp, v in zip(speed_stamps_ns.tolist(), speed_mps.tolist(), strict=True):
                    msg = twist(header=header(stamp=stamp_t(sec=stamp // 1_000_000_000,
                                                            nanosec=stamp % 1_000_000_000),
                                              frame_id="speed_monitor"),
                                twist=tw(linear=vec(x=v, y=0.0, z=0.0),
                                         angular=vec(x=0.0, y=0.0, z=0.0)))
                    writer.write(conn, stamp, store.serialize_cdr(msg, SPEED_TYPE))
        if path.exists():
            shutil.rmtree(path)
        tmp.rename(path)
        params_path = path.with_name(path.name + ".params.yaml")
        tmp_params = tmp_parent / params_path.name
        tmp_params.write_text(params_yaml, encoding="utf-8")
        tmp_params.replace(params_path)
    finally:
        shutil.rmtree(tmp_parent, ignore_errors=True)
    return path
