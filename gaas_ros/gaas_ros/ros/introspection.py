"""Any ROS message as plain Python (dict / flat row), by its field introspection."""

from __future__ import annotations

import array
import json
from typing import Any


def to_plain(msg: Any) -> Any:
    """Nested dicts and lists of numbers and strings."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple, array.array)) or type(msg).__name__ == "ndarray":
        return [to_plain(v) for v in msg]
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)
    if hasattr(msg, "item"):
        return msg.item()
    return msg


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """One flat row: nested fields joined by '.', number arrays indexed; lists of messages as JSON."""
    out: dict[str, Any] = {}
    if isinstance(value, dict):
        for k, v in value.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else k))
    elif isinstance(value, list):
        if all(isinstance(v, (int, float, bool)) for v in value):
            for i, v in enumerate(value):
                out[f"{prefix}[{i}]"] = v
        else:
            out[prefix] = json.dumps(value, ensure_ascii=False)
    else:
        out[prefix] = value
    return out


def to_yaml(value: Any, indent: int = 0) -> str:
    """`ros2 topic echo`-style text."""
    pad = "  " * indent
    if isinstance(value, dict):
        lines = []
        for k, v in value.items():
            if isinstance(v, dict) or (isinstance(v, list) and v and isinstance(v[0], dict)):
                lines.append(f"{pad}{k}:\n{to_yaml(v, indent + 1)}")
            else:
                lines.append(f"{pad}{k}: {_scalar(v)}")
        return "\n".join(lines)
    if isinstance(value, list):
        return "\n".join(f"{pad}-\n{to_yaml(v, indent + 1)}" if isinstance(v, dict) else f"{pad}- {_scalar(v)}"
                         for v in value)
    return f"{pad}{_scalar(value)}"


def _scalar(v: Any) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    if isinstance(v, str):
        return repr(v) if v == "" or v.strip() != v else v
    return str(v)
