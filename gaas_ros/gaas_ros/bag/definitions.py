"""Message types by name, and their full `ros2msg` definition text for MCAP schemas.

The text is the root .msg followed by every dependency after a line of 80 '=' and
`MSG: pkg/msg/Type`, as rosbag2 writes it.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from functools import lru_cache
from pathlib import Path

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80


class DefinitionError(LookupError):
    pass


def message_class(type_name: str) -> type:
    """`sensor_msgs/msg/JointState` → the Python class."""
    try:
        pkg, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{pkg}.{kind}"), name)
    except (ValueError, ImportError, AttributeError) as exc:
        raise DefinitionError(f"unknown message type {type_name!r}") from exc


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return dirs + [Path(sys.prefix) / "share"]


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    pkg, kind, name = type_name.split("/")
    for share in _share_dirs():
        path = share / pkg / kind / f"{name}.msg"
        if path.is_file():
            return path.read_text()
    raise DefinitionError(f"no {pkg}/{kind}/{name}.msg under {[str(d) for d in _share_dirs()]}")


def _dependencies(type_name: str, text: str) -> list[str]:
    pkg = type_name.split("/")[0]
    deps = []
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) < 2:
            continue
        base = re.sub(r"<=\d+$", "", re.sub(r"\[[^\]]*\]$", "", tokens[0]))
        if base in PRIMITIVES:          # constants are always primitive
            continue
        if base == "Header":
            deps.append("std_msgs/msg/Header")
        elif "/" in base:
            deps.append(f"{base.split('/')[0]}/msg/{base.split('/')[-1]}")
        else:
            deps.append(f"{pkg}/msg/{base}")
    return deps


@lru_cache(maxsize=None)
def full_definition(type_name: str) -> str:
    """Root definition, then every dependency (depth first, each once)."""
    root = msg_text(type_name)
    seen: list[str] = []

    def visit(t: str) -> None:
        for dep in _dependencies(t, msg_text(t)):
            if dep not in seen:
                seen.append(dep)
                visit(dep)

    visit(type_name)
    parts = [root.rstrip("\n")]
    for dep in seen:
        parts.append(f"{SEPARATOR}\nMSG: {dep}\n{msg_text(dep).rstrip(chr(10))}")
    return "\n".join(parts) + "\n"
