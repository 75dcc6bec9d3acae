"""Reading our MCAP recordings back: messages deserialized, plus the embedded scenario."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from mcap.reader import make_reader
from rclpy.serialization import deserialize_message

from ..core.errors import InputError
from ..ros.message_types import message_class

METADATA = "gaas_ros"


@dataclass(frozen=True)
class Record:
    topic: str
    type_name: str
    log_time: int
    publish_time: int
    data: bytes

    def message(self) -> Any:
        return deserialize_message(self.data, message_class(self.type_name))


def unreadable(path: object, exc: Exception) -> InputError:
    """The error for a file the mcap library cannot read (it raises several exception types)."""
    why = f"{exc.__class__.__name__}: {exc}" if str(exc) else exc.__class__.__name__
    return InputError(f"{path}: not a readable MCAP file ({why}); if the recording was cut off, "
                      f"`gaas bag info --recover {path}` shows what `gaas bag recover {path}` can salvage")


def _reader(f):
    try:
        return make_reader(f)
    except Exception as exc:
        raise unreadable(f.name, exc) from exc


def _open(path: str | Path):
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{path}: no such recording")
    return p.open("rb")


def records(path: str | Path, topics: list[str] | None = None) -> Iterator[Record]:
    with _open(path) as f:
        try:
            for schema, channel, msg in _reader(f).iter_messages(topics=topics, log_time_order=True):
                yield Record(channel.topic, schema.name if schema else "", msg.log_time, msg.publish_time, msg.data)
        except InputError:
            raise
        except Exception as exc:
            raise unreadable(path, exc) from exc


def summary(path: str | Path):
    with _open(path) as f:
        try:
            return _reader(f).get_summary()
        except InputError:
            raise
        except Exception as exc:
            raise unreadable(path, exc) from exc


def metadata(path: str | Path) -> dict[str, str]:
    """The gaas_ros metadata record (scenario text, method, mode, step), empty if absent."""
    with _open(path) as f:
        for m in _reader(f).iter_metadata():
            if m.name == METADATA:
                return dict(m.metadata)
    return {}
