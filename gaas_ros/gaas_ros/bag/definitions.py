"""Message types by name, and their full `ros2msg` definition text for MCAP schemas.

The text is what rosbag2_cpp's LocalMessageDefinitionSource writes: the root .msg file, then each
dependency (depth first, each once, a message's dependencies in sorted order) after a newline, a line
of 80 '=' and `MSG: <type>`, where <type> is the field type as the .msg file writes it
(`std_msgs/Header`, `builtin_interfaces/Time`; a type without a package gets the package of the file
that names it). Foxglove's parser (@foxglove/rosmsg) finds a dependency only under that name, not
under `std_msgs/msg/Header`.
"""

from __future__ import annotations

import os
import re
import sys
from functools import lru_cache
from pathlib import Path

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80
# rosbag2_cpp's MSG_FIELD_TYPE_REGEX: the type word at the start of a line ("foo_msgs/Bar" in
# "foo_msgs/Bar[] bar"); comment lines and bounded strings ("string<=8 s") do not match
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")


class DefinitionError(LookupError):
    pass


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return dirs + [Path(sys.prefix) / "share"]


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    """The .msg file of `pkg/msg/Type` or `pkg/Type`, as it is on disk."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts.insert(1, "msg")
    if len(parts) != 3 or not all(parts):
        raise DefinitionError(f"message type {type_name!r} is neither pkg/Type nor pkg/msg/Type")
    pkg, kind, name = parts
    for share in _share_dirs():
        path = share / pkg / kind / f"{name}.msg"
        if path.is_file():
            return path.read_text()
    raise DefinitionError(f"no {pkg}/{kind}/{name}.msg under {[str(d) for d in _share_dirs()]}")


def dependencies(text: str, package: str) -> list[str]:
    """The non-primitive field types of a .msg text, named as rosbag2 names them, sorted."""
    deps = set()
    for m in FIELD_TYPE.finditer(text):
        base = m.group(1)
        if base in PRIMITIVES:
            continue
        if base == "Header":                 # the ROS 1 shorthand still means std_msgs/Header
            base = "std_msgs/Header"
        deps.add(base if "/" in base else f"{package}/{base}")
    return sorted(deps)


@lru_cache(maxsize=None)
def full_definition(type_name: str) -> str:
    """Root definition, then every dependency (depth first, each once), byte for byte as rosbag2 writes it."""
    seen: set[str] = set()

    def expand(t: str) -> str:
        text = msg_text(t)
        out = text
        for dep in dependencies(text, t.split("/")[0]):
            if dep not in seen:
                seen.add(dep)
                out += f"\n{SEPARATOR}\nMSG: {dep}\n" + expand(dep)
        return out

    return expand(type_name)
