"""sensor_msgs/JointState, std_msgs/Float64 and rosgraph_msgs/Clock as CDR bytes, without rosidl objects.

Limitation: filling a rosidl message from Python costs ~20 µs, deserializing one ~25 µs (per message, per
    node), several times the loop's own work per step; this codec takes 4–8 µs.
Upstream: rosidl_generator_py's per-field conversion (C ↔ Python objects); no faster path in Jazzy.
Remove when: rclpy's publish and take of a JointState cost about what this codec costs (bench/lockstep.py).
Drift test: tests/ros/test_cdr.py

The control loop publishes and takes these serialized (rclpy's publish of bytes, a raw subscription):
filling a JointState through rosidl's setters and rclpy's deserialize cost several times this module's
encode and decode (docs/ros2.md).

The wire format is what rmw_fastrtps writes (OMG CDR, XCDR1): a 4-byte encapsulation header (00 01 00 00:
little-endian; 00 00: big-endian, decoded too), then the fields in order, each aligned to its own size
(8 for float64) counted from the end of the header; a string is uint32 length (with its NUL), its UTF-8
bytes and NUL; a sequence is uint32 count, then its elements. Padding is written as zeros (FastDDS leaves
it uninitialised, so bytes are not compared): tests/ros/test_cdr.py checks that rclpy reads what we write
as the same message, and that we read what rclpy writes as the same fields.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

NS = 1_000_000_000
LITTLE = b"\x00\x01\x00\x00"
_LE = LITTLE[:2]
_ORDER = {_LE: "<", b"\x00\x00": ">"}               # CDR_LE, CDR_BE
_STAMP = struct.Struct("<iI")
_FLOAT64 = struct.Struct("<4sd")                   # header, then the double at body offset 0 (aligned)


class CdrError(ValueError):
    """Bytes that are not a well-formed message of the expected type."""


class JointSample(NamedTuple):
    """A decoded JointState: the fields the loop reads (`stamp` in integer nanoseconds)."""
    stamp: int
    frame_id: str
    name: list[str]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


def _pad(offset: int, size: int) -> int:
    return -offset % size


def _cdr_string(text: str) -> bytes:
    raw = text.encode() + b"\x00"
    return struct.pack("<I", len(raw)) + raw


class JointStateCodec:
    """JointState bytes for one fixed list of names (a topic's labels) and an empty frame_id: the part after
    the stamp up to `position` is built once, and a message that has exactly that part is decoded without
    reading its strings again."""

    def __init__(self, names: Sequence[str]) -> None:
        self.names = list(names)
        head = bytearray(_cdr_string(""))                # frame_id, at body offset 8
        head += b"\x00" * _pad(8 + len(head), 4) + struct.pack("<I", len(names))
        for n in names:
            head += b"\x00" * _pad(8 + len(head), 4) + _cdr_string(n)
        self.head = bytes(head)
        self.offset = 8 + len(head)                  # body offset where `position` starts

    def encode(self, stamp_ns: int, position: np.ndarray, velocity: np.ndarray | None = None,
               effort: np.ndarray | None = None) -> bytes:
        out = bytearray(LITTLE)
        out += _STAMP.pack(*divmod(stamp_ns, NS))
        out += self.head
        for values in (position, velocity, effort):
            n = 0 if values is None else len(values)
            out += b"\x00" * _pad(len(out) - 4, 4) + struct.pack("<I", n)
            if n:
                out += b"\x00" * _pad(len(out) - 4, 8)
                out += np.ascontiguousarray(values, dtype="<f8").tobytes()
        return bytes(out)

    def decode(self, data: bytes) -> JointSample:
        """decode_joint_state(data), sooner when the message carries this codec's names."""
        data = bytes(data)
        end = 4 + self.offset
        if data[:2] != _LE or data[12:end] != self.head:
            return decode_joint_state(data)
        sec, nanosec = _STAMPS[_LE](data, 4)
        u32, dtype = _UINT32[_LE], _DOUBLES[_LE]
        position, at = _doubles(data, end, u32, dtype)
        velocity, at = _doubles(data, at, u32, dtype)
        effort, at = _doubles(data, at, u32, dtype)
        return JointSample(sec * NS + nanosec, "", list(self.names), position, velocity, effort)


def decode_joint_state(data: bytes) -> JointSample:
    """A JointState from its CDR bytes, else CdrError saying what is malformed and where (offsets count
    from the end of the encapsulation header)."""
    data = bytes(data)
    order = data[:2]
    if order not in _ORDER or len(data) < 4:
        raise CdrError(f"not CDR: encapsulation header {data[:4].hex() or 'missing'}")
    u32, stamp, dtype = _UINT32[order], _STAMPS[order], _DOUBLES[order]
    _need(data, 4, 8)
    sec, nanosec = stamp(data, 4)
    frame_id, at = _string(data, 12, u32)
    at += -at % 4
    _need(data, at, 4)
    count = u32(data, at)[0]
    at += 4
    if 5 * count > len(data) - at:                   # each name takes ≥ 5 bytes: a corrupt count, not a huge list
        raise CdrError(f"name: {count} strings cannot fit in the {len(data) - at} bytes left")
    names = []
    for _ in range(count):
        name, at = _string(data, at + -at % 4, u32)
        names.append(name)
    position, at = _doubles(data, at, u32, dtype)
    velocity, at = _doubles(data, at, u32, dtype)
    effort, at = _doubles(data, at, u32, dtype)
    return JointSample(sec * NS + nanosec, frame_id, names, position, velocity, effort)


# Offsets are absolute below; CDR aligns from the end of the 4-byte header (the same 4-alignment, not 8).
_UINT32 = {k: struct.Struct(v + "I").unpack_from for k, v in _ORDER.items()}
_STAMPS = {k: struct.Struct(v + "iI").unpack_from for k, v in _ORDER.items()}
_DOUBLES = {k: np.dtype(v + "f8") for k, v in _ORDER.items()}


def _need(data: bytes, at: int, size: int) -> None:
    if at + size > len(data):
        raise CdrError(f"truncated: {size} bytes wanted at offset {at - 4}, the body has {len(data) - 4}")


def _string(data: bytes, at: int, u32) -> tuple[str, int]:
    _need(data, at, 4)
    n = u32(data, at)[0]
    at += 4
    _need(data, at, n)
    if n == 0 or data[at + n - 1] != 0:
        raise CdrError(f"string at offset {at - 4} is not NUL-terminated")
    try:
        return data[at:at + n - 1].decode(), at + n
    except UnicodeDecodeError as exc:
        raise CdrError(f"string at offset {at - 4} is not UTF-8: {exc}") from None


def _doubles(data: bytes, at: int, u32, dtype: np.dtype) -> tuple[np.ndarray, int]:
    at += -at % 4
    _need(data, at, 4)
    n = u32(data, at)[0]
    at += 4
    if n == 0:
        return _EMPTY, at
    at += -(at - 4) % 8
    _need(data, at, 8 * n)
    return np.frombuffer(data, dtype=dtype, count=n, offset=at).astype(float), at + 8 * n


_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


def float64(value: float) -> bytes:
    """std_msgs/Float64."""
    return _FLOAT64.pack(LITTLE, value)


def clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    return LITTLE + _STAMP.pack(*divmod(stamp_ns, NS))


def decode_clock(data: bytes) -> int:
    """rosgraph_msgs/Clock: its time in ns."""
    _need(data, 0, 12)
    sec, nanosec = struct.unpack(_ORDER.get(bytes(data[:2]), "<") + "iI", data[4:12])
    return sec * NS + nanosec
