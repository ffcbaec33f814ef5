"""CDR decoding of the contract's messages into numpy arrays: ``sensor_msgs/msg/Imu`` (a
vectorised fast path for same-layout messages, else the rosbags typestore) and
``geometry_msgs/msg/TwistStamped``.

A payload that cannot be decoded is one :class:`~crash_pipeline.errors.CrashInputError` naming
the file, the topic and the message index.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np

from crash_pipeline.errors import CrashInputError
from crash_pipeline.io.bag_contract import IMU_TYPE, SPEED, SPEED_TYPE

# sensor_msgs/Imu after the header: orientation (4), its covariance (9), angular_velocity (3),
# its covariance (9), linear_acceleration (3), its covariance (9): 37 float64.
_IMU_DOUBLES = 37
_ANGVEL, _ANGCOV, _LINACC = 13, 16, 25

ImuArrays = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def decode_imu(bag: Path, topic: str, raws: list[bytes]) -> ImuArrays:
    """Stamps (ns), linear acceleration, angular velocity and angular_velocity_covariance[0]."""
    fast = decode_imu_fast(raws)
    if fast is not None:
        return fast
    return decode_imu_typestore(bag, topic, raws)


def decode_imu_fast(raws: list[bytes]) -> ImuArrays | None:
    """Vectorised CDR decoding when every message has the same layout (the usual case).

    A recorded test has one frame_id, so every Imu message has the same size and field offsets;
    reading them as one 2-D buffer is ~50x faster than deserialising 33,000 messages one by one.
    Returns None (use the general path) for anything unusual.
    """
    size = len(raws[0])
    if size < 16 or any(len(r) != size for r in raws):
        return None
    return decode_imu_rows(np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws),
                                                                                 size))


def decode_imu_rows(buf: np.ndarray) -> ImuArrays | None:
    """:func:`decode_imu_fast` on an ``(n, size)`` uint8 array of CDR payloads."""
    rows = _stamped_rows(buf, _IMU_DOUBLES, fields=((_LINACC, 3), (_ANGVEL, 3), (_ANGCOV, 1)))
    if rows is None:
        return None
    stamps, (acc, gyro, cov) = rows
    return stamps, acc, gyro, cov[:, 0]


def _stamped_rows(buf: np.ndarray, n_doubles: int,
                  fields: tuple[tuple[int, int], ...] | None = None
                  ) -> tuple[np.ndarray, np.ndarray | list[np.ndarray]] | None:
    """Stamps (ns) and the ``n_doubles`` float64 after the header of same-layout CDR
    messages ``std_msgs/Header`` + float64 fields, as an ``(n, size)`` uint8 array; None if
    the layout is any other (big-endian, frame_ids of different lengths, other sizes).
    ``fields``: only these (first double, count) columns, one ``(n, count)`` array each
    (copying only what is read)."""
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
    if offset + 8 * n_doubles != body.shape[1]:
        return None
    sec = body[:, 0:4].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = body[:, 4:8].copy().view("<u4")[:, 0].astype(np.int64)
    stamps = sec * 1_000_000_000 + nsec
    if fields is None:
        return stamps, body[:, offset:].copy().view("<f8")
    return stamps, [body[:, offset + 8 * i:offset + 8 * (i + n)].copy().view("<f8")
                    for i, n in fields]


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


def decode_imu_typestore(bag: Path, topic: str, raws: list[bytes]) -> ImuArrays:
    """:func:`decode_imu` message by message through the rosbags typestore (any layout)."""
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


def decode_speed(bag: Path, raws: list[bytes]) -> tuple[np.ndarray, np.ndarray]:
    """Stamps (ns) and ``twist.linear.x`` (m/s) of the speed monitor's messages: read with
    numpy when they share one layout (importing the rosbags typestore alone takes ~0.13 s of
    every command's start-up), else message by message through the typestore."""
    size = len(raws[0]) if raws else 0
    if size >= 16 and all(len(r) == size for r in raws):
        # geometry_msgs/TwistStamped after the header: linear (3), angular (3) float64
        rows = _stamped_rows(np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(-1, size), 6)
        if rows is not None:
            return rows[0], rows[1][:, 0].copy()
    n = len(raws)
    stamps = np.empty(n, dtype=np.int64)
    speed = np.empty(n)
    for i, msg in enumerate(_deserialize_all(bag, SPEED, raws, SPEED_TYPE)):
        stamps[i] = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        speed[i] = msg.twist.linear.x
    return stamps, speed
