"""gaas bag recover: a recording cut off anywhere gives back exactly its complete messages, in order."""

from __future__ import annotations

import subprocess
import sys

from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType, Writer

from gaas_ros.bag.definitions import full_definition
from gaas_ros.bag.reader import records
from gaas_ros.bag.recover import recover, scan

from paths import ROOT

N, FLUSH_EVERY = 300, 40


def _recording(path) -> list[bytes]:
    """A JointState recording flushed every FLUSH_EVERY messages (as the recorder does on a timer)."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    payloads = []
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile=Profile.ROS2, library="test")
        w.add_metadata("gaas_ros", {"mode": "lockstep"})
        sid = w.register_schema("sensor_msgs/msg/JointState", SchemaEncoding.ROS2,
                                full_definition("sensor_msgs/msg/JointState").encode())
        cid = w.register_channel("/plant/state", MessageEncoding.CDR, sid)
        for k in range(N):
            msg = JointState()
            msg.header.stamp.sec = k
            msg.position = [float(k), -float(k)]
            data = serialize_message(msg)
            payloads.append(data)
            w.add_message(cid, k, data, k, k)
            if (k + 1) % FLUSH_EVERY == 0:
                w.flush()
        w.finish()
    return payloads


@settings(max_examples=40, deadline=None)
@given(cut=st.floats(0.05, 0.999))
def test_a_truncated_recording_gives_back_a_prefix(tmp_path_factory, cut):
    tmp = tmp_path_factory.mktemp("rec")
    whole = tmp / "whole.mcap"
    payloads = _recording(whole)
    data = whole.read_bytes()
    cut_at = int(len(data) * cut)
    damaged = tmp / "damaged.mcap"
    damaged.write_bytes(data[:cut_at])
    out = tmp / "out.mcap"
    s = recover(damaged, out)
    assert not s.complete and s.stopped
    got = [r.data for r in records(out)]
    assert got == payloads[: len(got)]                     # in order, nothing invented, nothing garbled
    # every chunk flushed completely before the cut survives
    flushed_before_cut = sum(1 for k in range(FLUSH_EVERY, N + 1, FLUSH_EVERY)
                             if _offset_after_chunk(whole, k) <= cut_at) * FLUSH_EVERY
    assert len(got) >= flushed_before_cut


def _offset_after_chunk(path, k: int) -> int:
    """End offset of the chunk holding message k − 1 (from the intact file's chunk index)."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        idx = make_reader(f).get_summary().chunk_indexes
    chunk = sorted(idx, key=lambda c: c.chunk_start_offset)[(k - 1) // FLUSH_EVERY]
    return chunk.chunk_start_offset + chunk.chunk_length


def test_an_intact_recording_is_complete(tmp_path):
    path = tmp_path / "ok.mcap"
    payloads = _recording(path)
    s = scan(path)
    assert s.complete and [m.data for m in s.messages] == payloads and s.counts() == {"/plant/state": N}


def test_cli_recover_and_info(tmp_path):
    path = tmp_path / "cut.mcap"
    _recording(tmp_path / "whole.mcap")
    data = (tmp_path / "whole.mcap").read_bytes()
    path.write_bytes(data[: len(data) // 2])
    run = lambda *a: subprocess.run([sys.executable, "-m", "gaas_ros.cli", "bag", *a], cwd=ROOT,  # noqa: E731
                                    capture_output=True, text=True, timeout=60)
    info = run("info", str(path), "--recover")
    assert info.returncode == 0 and "truncated" in info.stdout and "/plant/state:" in info.stdout, info.stderr
    rec = run("recover", str(path))
    assert rec.returncode == 0, rec.stderr
    n = int(rec.stdout.split("salvaged ")[1].split()[0])
    assert 0 < n < N and sum(1 for _ in records(tmp_path / "cut.recovered.mcap")) == n
    plain = run("info", str(path))
    assert plain.returncode != 0 and "Traceback" not in plain.stderr and f"gaas bag recover {path}" in plain.stderr
