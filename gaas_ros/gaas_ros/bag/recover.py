"""Salvage a recording that was cut off (recorder killed, disk full): read its records in order up
to the first incomplete one and write every complete message to a new, finalized MCAP.

The recorder flushes a chunk every FLUSH_PERIOD (bag/recorder.py), so a kill -9 loses at most the
messages of that last period.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.well_known import Profile
from mcap.writer import CompressionType, Writer

from ..core.errors import InputError

MAGIC = b"\x89MCAP0\r\n"


@dataclass
class Salvage:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)
    complete: bool = False                   # the file ended with its footer (nothing to recover)
    stopped: str = ""                        # why the scan stopped early

    def counts(self) -> dict[str, int]:
        out = {ch.topic: 0 for ch in self.channels.values()}
        for m in self.messages:
            out[self.channels[m.channel_id].topic] += 1
        return out


def scan(path: str | Path) -> Salvage:
    """Every complete record of `path`, in file order, up to the first damaged or missing one."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such recording")
    out = Salvage()
    with p.open("rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise InputError(f"{path}: not an MCAP file (no MCAP magic at its start)")
        f.seek(0)
        try:
            for rec in StreamReader(f, validate_crcs=True).records:
                if isinstance(rec, Schema):
                    out.schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    out.channels[rec.id] = rec
                elif isinstance(rec, Message) and rec.channel_id in out.channels:
                    out.messages.append(rec)
                elif isinstance(rec, Metadata):
                    out.metadata.append(rec)
            out.complete = True
        except Exception as exc:  # noqa: BLE001 - the mcap library raises many types at a truncation
            out.stopped = f"{exc.__class__.__name__}: {exc}" if str(exc) else exc.__class__.__name__
    return out


def recover(path: str | Path, output: str | Path) -> Salvage:
    """Write the salvaged records of `path` to `output` (finalized: summary, indexes, statistics)."""
    s = scan(path)
    if Path(output).resolve() == Path(path).resolve():
        raise InputError(f"{output}: the recovered file must not overwrite the damaged one")
    with open(output, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile=Profile.ROS2, library="gaas_ros bag recover")
        for m in s.metadata:
            w.add_metadata(m.name, m.metadata)
        schema_ids = {sid: w.register_schema(sc.name, sc.encoding, sc.data) for sid, sc in s.schemas.items()}
        channel_ids = {cid: w.register_channel(ch.topic, ch.message_encoding, schema_ids.get(ch.schema_id, 0),
                                               ch.metadata) for cid, ch in s.channels.items()}
        for m in s.messages:
            w.add_message(channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence)
        w.finish()
    return s


def report(s: Salvage, path: str | Path, output: str | Path | None = None) -> str:
    counts = s.counts()
    head = (f"{path}: complete (footer present); {len(s.messages)} messages" if s.complete else
            f"{path}: truncated ({s.stopped}); salvaged {len(s.messages)} messages on {len(counts)} topics")
    lines = [head + (f" → {output}" if output else "")]
    lines += [f"  {topic}: {n}" for topic, n in sorted(counts.items())]
    return "\n".join(lines)
