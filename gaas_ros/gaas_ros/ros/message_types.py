"""Message classes by type name (`sensor_msgs/msg/JointState`), for tools that handle any message type."""

from __future__ import annotations

import importlib


class UnknownMessageType(LookupError):
    pass


def message_class(type_name: str) -> type:
    """`sensor_msgs/msg/JointState` → the Python class."""
    try:
        pkg, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise UnknownMessageType(f"unknown message type {type_name!r}") from exc
