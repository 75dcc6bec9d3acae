"""Message <-> numpy conversion with validation; stamps <-> seconds."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from sensor_msgs.msg import JointState

NS = 1_000_000_000


class MessageError(ValueError):
    """A message that cannot be used: says which topic and what was wrong."""


def stamp_ns(t: float) -> int:
    return int(round(t * NS))


def to_time(t: float) -> Time:
    ns = stamp_ns(t)
    return Time(sec=ns // NS, nanosec=ns % NS)


def from_time(stamp: Time) -> int:
    """Stamp in integer nanoseconds (exact)."""
    return int(stamp.sec) * NS + int(stamp.nanosec)


def joint_state(t: float, values: np.ndarray, labels: list[str], velocity: np.ndarray | None = None) -> JointState:
    msg = JointState()
    msg.header.stamp = to_time(t)
    msg.name = list(labels)
    msg.position = [float(v) for v in values]
    if velocity is not None:
        msg.velocity = [float(v) for v in velocity]
    return msg


def vector(msg: JointState, size: int, topic: str) -> np.ndarray:
    """`position` as a finite vector of `size` entries, else MessageError."""
    values = np.asarray(msg.position, dtype=float)
    if values.size != size:
        raise MessageError(f"{topic}: expected {size} position entries, got {values.size}")
    if not np.all(np.isfinite(values)):
        raise MessageError(f"{topic}: position has non-finite entries {values.tolist()}")
    return values


def optional_vector(values: object, size: int, topic: str, field: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return np.zeros(size)
    if arr.size != size or not np.all(np.isfinite(arr)):
        raise MessageError(f"{topic}: {field} must have {size} finite entries, got {arr.tolist()}")
    return arr


def labels(prefix: str, n: int) -> list[str]:
    return [f"{prefix}[{i}]" for i in range(n)]


# Jumps of û are announced on abstract/jumps, one message per step (stamp t_k), holding every jump in
# (t_{k-1}, t_k]: for each, [τ, û(τ⁻)…, û(τ⁺)…, x̂(τ)…] in `position`, labelled in `name`.

def jumps_message(t: float, jumps: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]) -> JointState:
    values: list[float] = []
    names: list[str] = []
    for j, (tau, um, up, xh) in enumerate(jumps):
        names += [f"jump{j}.tau"] + [f"jump{j}.{n}" for n in labels("uhat_minus", um.size) +
                                     labels("uhat_plus", up.size) + labels("xhat", xh.size)]
        values += [tau, *um, *up, *xh]
    return joint_state(t, np.asarray(values), names)


def parse_jumps(msg: JointState, mr: int, nr: int, topic: str) -> list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]:
    values = np.asarray(msg.position, dtype=float)
    width = 1 + 2 * mr + nr
    if values.size % width or not np.all(np.isfinite(values)):
        raise MessageError(f"{topic}: expected a multiple of {width} finite entries, got {values.size}")
    out = []
    for row in values.reshape(-1, width):
        out.append((float(row[0]), row[1:1 + mr], row[1 + mr:1 + 2 * mr], row[1 + 2 * mr:]))
    return out


def status(name: str, level: int, message: str, values: dict[str, object], hardware_id: str = "gaas_ros"
           ) -> DiagnosticStatus:
    return DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=_fmt(v)) for k, v in values.items()])


def diagnostics(stamp_t: float, statuses: list[DiagnosticStatus]) -> DiagnosticArray:
    arr = DiagnosticArray()
    arr.header.stamp = to_time(stamp_t)
    arr.status = statuses
    return arr


def _fmt(v: object) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    return str(v)


def level_value(level: object) -> int:
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


OK, WARN, ERROR = (level_value(v) for v in (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR))


