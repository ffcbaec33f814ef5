"""The pipeline's batch messages as CDR bytes, read and written with numpy.

A batch carries tens of thousands of float64 values. rclpy converts each ``float64[]`` field
between its C struct and an ``array('d')``, and the nodes convert that to numpy and back; here
the serialized message (``create_subscription(..., raw=True)``, ``Publisher.publish(bytes)``)
is read as numpy views of the received bytes and written from numpy in one buffer. The layout
is plain CDR (XCDR1, little endian) as Fast DDS writes it for these types: every primitive
aligned to its size (8 at most) from the start of the payload, after the 4-byte encapsulation
header; a string is a uint32 length (with the NUL), its bytes and a NUL; a sequence a uint32
count and its elements. Only the message types listed in ``FIELDS`` are handled.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR, little endian, no options

#: std_msgs/Header as (stamp sec, stamp nanosec, frame_id)
Header = tuple[int, int, str]
EMPTY_HEADER: Header = (0, 0, "")

# field kinds: header, u64, f64, bool, str, str[], f64[]
FIELDS: dict[str, tuple[tuple[str, str], ...]] = {
    "SampleBatch": (("header", "header"), ("seq", "u64"), ("first_index", "u64"),
                    ("sample_rate_hz", "f64"), ("channels", "str[]"), ("t_s", "f64[]"),
                    ("data", "f64[]"), ("final", "bool")),
    "Kinematics": (("header", "header"), ("seq", "u64"), ("first_index", "u64"),
                   ("t_s", "f64[]"), ("accel_mps2", "f64[]"), ("accel_cfc60_mps2", "f64[]"),
                   ("velocity_mps", "f64[]"), ("crush_m", "f64[]"),
                   ("yaw_rate_radps", "f64[]"), ("final", "bool"), ("summary_json", "str")),
    "ModelState": (("header", "header"), ("seq", "u64"), ("first_index", "u64"),
                   ("model", "str"), ("t_s", "f64[]"), ("accel_mps2", "f64[]"),
                   ("velocity_mps", "f64[]"), ("crush_m", "f64[]"), ("in_contact", "bool"),
                   ("final", "bool"), ("summary_json", "str")),
    "Residuals": (("header", "header"), ("seq", "u64"), ("first_index", "u64"),
                  ("t_s", "f64[]"), ("accel_mps2", "f64[]"), ("velocity_mps", "f64[]"),
                  ("crush_m", "f64[]"), ("final", "bool")),
    "Ack": (("header", "header"), ("node", "str"), ("seq", "u64")),
}
_DEFAULTS = {"header": EMPTY_HEADER, "u64": 0, "f64": 0.0, "bool": False, "str": "",
             "str[]": (), "f64[]": np.empty(0)}


class CDRError(ValueError):
    """The bytes are not a message of the expected type."""


def _pad(pos: int, size: int) -> int:
    return (-pos) % size


def decode(kind: str, raw: bytes) -> SimpleNamespace:
    """The fields of a ``kind`` message (``float64[]`` as read-only numpy views of ``raw``)."""
    if raw[:2] != _ENCAPSULATION[:2]:
        raise CDRError(f"{kind}: not little-endian CDR (encapsulation {raw[:4].hex()})")
    buf = memoryview(raw)[4:]
    pos = 0
    out: dict[str, Any] = {}

    def u32() -> int:
        nonlocal pos
        pos += _pad(pos, 4)
        (v,) = struct.unpack_from("<I", buf, pos)
        pos += 4
        return v

    def string() -> str:
        nonlocal pos
        n = u32()
        s = bytes(buf[pos:pos + n - 1]).decode() if n else ""
        pos += n
        return s

    try:
        for name, typ in FIELDS[kind]:
            if typ == "header":
                sec, nsec = struct.unpack_from("<iI", buf, pos)
                pos += 8
                out[name] = (sec, nsec, string())
            elif typ in ("u64", "f64"):
                pos += _pad(pos, 8)
                (out[name],) = struct.unpack_from("<Q" if typ == "u64" else "<d", buf, pos)
                pos += 8
            elif typ == "bool":
                out[name] = buf[pos] != 0
                pos += 1
            elif typ == "str":
                out[name] = string()
            elif typ == "str[]":
                out[name] = [string() for _ in range(u32())]
            else:  # f64[]
                n = u32()
                if n:
                    pos += _pad(pos, 8)
                out[name] = np.frombuffer(buf, dtype="<f8", count=n, offset=pos)
                pos += 8 * n
    except (struct.error, ValueError, IndexError) as err:
        raise CDRError(f"{kind}: truncated or malformed message ({err})") from None
    return SimpleNamespace(**out)


@dataclass
class _Writer:
    parts: list
    pos: int = 0

    def raw(self, b: bytes | memoryview) -> None:
        self.parts.append(b)
        self.pos += len(b)

    def align(self, size: int) -> None:
        if (p := _pad(self.pos, size)):
            self.raw(b"\x00" * p)

    def u32(self, v: int) -> None:
        self.align(4)
        self.raw(struct.pack("<I", v))

    def string(self, s: str) -> None:
        b = s.encode() + b"\x00"
        self.u32(len(b))
        self.raw(b)


def encode(kind: str, **fields: Any) -> bytes:
    """A ``kind`` message as CDR bytes; ``float64[]`` fields from numpy arrays (one copy)."""
    w = _Writer([_ENCAPSULATION])
    w.pos = 0
    unknown = set(fields) - {n for n, _ in FIELDS[kind]}
    if unknown:
        raise TypeError(f"{kind} has no field(s) {', '.join(sorted(unknown))}")
    for name, typ in FIELDS[kind]:
        v = fields.get(name, _DEFAULTS[typ])
        if typ == "header":
            sec, nsec, frame = v
            w.raw(struct.pack("<iI", int(sec), int(nsec)))
            w.string(frame)
        elif typ in ("u64", "f64"):
            w.align(8)
            w.raw(struct.pack("<Q" if typ == "u64" else "<d", v))
        elif typ == "bool":
            w.raw(b"\x01" if v else b"\x00")
        elif typ == "str":
            w.string(v)
        elif typ == "str[]":
            w.u32(len(v))
            for s in v:
                w.string(s)
        else:
            a = np.ascontiguousarray(v, dtype="<f8").reshape(-1)
            w.u32(a.size)
            if a.size:
                w.align(8)
                w.raw(memoryview(a).cast("B"))
    return b"".join(w.parts)
