"""ros/compat/cdr.py against rclpy's own serialization: what we encode rclpy decodes to the same message, what
rclpy encodes we decode to the same fields, and malformed bytes are a CdrError, never another exception."""

from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from hypothesis import given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from gaas_ros.ros.compat import cdr
from gaas_ros.ros.messages import MessageError, decode

TEXT = st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=12)  # UTF-8; no NUL
NAMES = st.lists(TEXT, max_size=6)
DOUBLES = st.lists(st.floats(allow_nan=False, width=64), max_size=7)
STAMPS = st.integers(0, (2**31 - 1) * cdr.NS)


def _message(stamp: int, frame: str, names, position, velocity, effort) -> JointState:
    msg = JointState()
    msg.header.stamp = Time(sec=stamp // cdr.NS, nanosec=stamp % cdr.NS)
    msg.header.frame_id = frame
    msg.name, msg.position, msg.velocity, msg.effort = names, position, velocity, effort
    return msg


@settings(max_examples=300, deadline=None)
@given(STAMPS, NAMES, DOUBLES, DOUBLES)
def test_encoded_bytes_are_what_rclpy_reads(stamp, names, position, velocity):
    data = cdr.JointStateCodec(names).encode(stamp, np.array(position), np.array(velocity) if velocity else None)
    assert deserialize_message(data, JointState) == _message(stamp, "", names, position, velocity, [])


@settings(max_examples=300, deadline=None)
@given(STAMPS, TEXT, NAMES, DOUBLES, DOUBLES, DOUBLES)
def test_rclpy_bytes_decode_to_the_same_fields(stamp, frame, names, position, velocity, effort):
    s = cdr.decode_joint_state(serialize_message(_message(stamp, frame, names, position, velocity, effort)))
    assert (s.stamp, s.frame_id, s.name) == (stamp, frame, names)
    for got, want in ((s.position, position), (s.velocity, velocity), (s.effort, effort)):
        assert got.dtype == np.float64 and got.tolist() == want


def test_big_endian_is_decoded():
    """CDR_BE (encapsulation 00 00) from a big-endian publisher: the same fields."""
    body = (b"\x00\x00\x00\x00" + (3).to_bytes(4, "big") + (7).to_bytes(4, "big") + (1).to_bytes(4, "big") + b"\x00"
            + b"\x00" * 3 + (1).to_bytes(4, "big") + (2).to_bytes(4, "big") + b"a\x00" + b"\x00" * 2
            + (1).to_bytes(4, "big") + np.array([1.5], dtype=">f8").tobytes()
            + (0).to_bytes(4, "big") * 2)
    s = cdr.decode_joint_state(body)
    assert (s.stamp, s.name, s.position.tolist(), s.velocity.size) == (3 * cdr.NS + 7, ["a"], [1.5], 0)


def test_float64_and_clock():
    assert deserialize_message(cdr.float64(-0.125), Float64).data == -0.125
    assert deserialize_message(cdr.clock(12 * cdr.NS + 34), Clock).clock == Time(sec=12, nanosec=34)


def test_every_truncation_and_corruption_is_a_named_error():
    """Each prefix of a valid message, and each single corrupted byte, either decodes or raises
    MessageError naming the topic; nothing else escapes (struct.error, IndexError, MemoryError)."""
    data = cdr.JointStateCodec(["uhat[0]", "jumps"]).encode(5 * cdr.NS, np.array([0.5, 2.0]), np.array([0.1, 0.0]))
    for n in range(len(data)):         # (rclpy's bytes may end in padding: a prefix of those can be whole)
        with pytest.raises(MessageError, match="/abstract/input: malformed sensor_msgs/JointState"):
            decode(data[:n], "/abstract/input")
    for i in range(len(data)):
        for value in (0x00, 0x7F, 0xFF):
            corrupt = data[:i] + bytes([value]) + data[i + 1:]
            try:
                decode(corrupt, "/abstract/input")
            except MessageError as exc:
                assert "/abstract/input" in str(exc)


def test_a_huge_count_is_refused_without_allocating():
    data = bytearray(serialize_message(_message(0, "", ["a"], [1.0], [], [])))
    data[20:24] = (2**32 - 1).to_bytes(4, "little")          # name's count
    with pytest.raises(cdr.CdrError, match="cannot fit"):
        cdr.decode_joint_state(bytes(data))
    data = bytearray(serialize_message(_message(0, "", [], [1.0], [], [])))
    data[24:28] = (2**31).to_bytes(4, "little")               # position's count
    with pytest.raises(cdr.CdrError, match="truncated"):
        cdr.decode_joint_state(bytes(data))


@settings(max_examples=300, deadline=None)
@given(NAMES, STAMPS, TEXT, NAMES, DOUBLES, DOUBLES, st.booleans())
def test_a_codec_decodes_what_the_general_decoder_does(expected, stamp, frame, names, position, velocity, same):
    """The codec's shortcut (a message with exactly its names and no frame_id) and its fallback both agree
    with decode_joint_state, whatever the message carries."""
    if same:
        names, frame = expected, ""
    data = serialize_message(_message(stamp, frame, names, position, velocity, []))
    got, want = cdr.JointStateCodec(expected).decode(data), cdr.decode_joint_state(data)
    assert (got.stamp, got.frame_id, got.name) == (want.stamp, want.frame_id, want.name)
    for a, b in zip(got[3:], want[3:]):
        assert a.tolist() == b.tolist()
