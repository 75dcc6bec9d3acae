"""Message <-> numpy conversion with validation; stamps <-> seconds.

abstract/input (sensor_msgs/JointState) carries labelled entries; `name[i]` labels `position[i]` and
`velocity[i]` (JointState's rule: the arrays are as long as `name`):

    name      uhat[0] … uhat[m−1]  sup_rate              sup_xhat         sup_uhat         jumps
    position  û(t_k⁺)              sup ‖dû/dt‖           sup ‖x̂‖          sup ‖û‖          number of jumps
    velocity  dû/dt(t_k⁺)          0                     0                0                0

The sups are over the step's interval (t_{k−1}, t_k] (the instant t_0 for the first step); +inf says the
planner cannot bound that quantity. abstract/jumps is published only for a step whose `jumps` > 0.

The loop's JointStates go out and come in as CDR bytes (ros/compat/cdr.py): `joint_state` builds the bytes,
`decode` reads them into a JointSample (the fields read below: name, position, velocity, stamp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..core.rollout import IntervalBound
from .compat.cdr import NS, CdrError, JointSample, JointStateCodec, decode_joint_state
from .names import ABSTRACT_INPUT, ABSTRACT_STATE, PLANT_INPUT, PLANT_STATE

if TYPE_CHECKING:
    from ..core.scenario import Scenario


class MessageError(ValueError):
    """A message that cannot be used: says which topic and what was wrong."""


def stamp_ns(t: float) -> int:
    return int(round(t * NS))


def to_time(t: float) -> Time:
    ns = stamp_ns(t)
    return Time(sec=ns // NS, nanosec=ns % NS)


def joint_state(t: float, values: np.ndarray, labels: tuple[str, ...], velocity: np.ndarray | None = None,
                effort: np.ndarray | None = None) -> bytes:
    """A sensor_msgs/JointState (CDR bytes, for a publisher of that type) stamped t."""
    return codec(tuple(labels)).encode(stamp_ns(t), values, velocity, effort)


@lru_cache(maxsize=64)
def codec(labels: tuple[str, ...]) -> JointStateCodec:
    """The codec of one list of labels."""
    return JointStateCodec(labels)


def decode(data: bytes, topic: str, labels: tuple[str, ...] | None = None) -> JointSample:
    """A JointState taken raw from `topic`, else MessageError; `labels`: the names it should carry (such a
    message is decoded sooner; any other still decodes)."""
    try:
        return decode_joint_state(data) if labels is None else codec(labels).decode(data)
    except CdrError as exc:
        raise MessageError(f"{topic}: malformed sensor_msgs/JointState: {exc}") from None


def vector(msg: JointSample, size: int, topic: str) -> np.ndarray:
    """`position` as a finite vector of `size` entries, else MessageError."""
    values = msg.position
    if values.size != size:
        raise MessageError(f"{topic}: expected {size} position entries, got {values.size}")
    if not np.isfinite(values).all():
        raise MessageError(f"{topic}: position has non-finite entries {values.tolist()}")
    return values


def held_input(msg: JointSample, m: int, topic: str) -> np.ndarray | None:
    """plant/state's effort in realtime: the u the plant held over the step into x_k (None: empty, as in
    lockstep and at t0), else MessageError."""
    u = msg.effort
    if u.size == 0:
        return None
    if u.size != m or not np.isfinite(u).all():
        raise MessageError(f"{topic}: effort (the u held over the step) must have {m} finite entries, got {u.tolist()}")
    return u


def optional_vector(values: object, size: int, topic: str, field: str) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.size == 0:
        return np.zeros(size)
    if arr.size != size or not np.all(np.isfinite(arr)):
        raise MessageError(f"{topic}: {field} must have {size} finite entries, got {arr.tolist()}")
    return arr


def labels(prefix: str, n: int) -> tuple[str, ...]:
    return tuple(f"{prefix}[{i}]" for i in range(n))


PREFIXES = {PLANT_STATE: "x", PLANT_INPUT: "u", ABSTRACT_STATE: "xhat", ABSTRACT_INPUT: "uhat"}


def topic_labels(topic: str, n: int) -> tuple[str, ...]:
    """The names of a JointState topic's first n entries as the nodes publish them: x[0], …, u[0], …
    (abstract/input has INPUT_EXTRAS after them)."""
    return labels(PREFIXES[topic], n)


def state_labels(scenario: Scenario) -> tuple[str, ...]:
    """plant/state's names: a MuJoCo plant's joints (core/plants.joint_labels), else x[0], …"""
    return scenario.plant.labels or topic_labels(PLANT_STATE, scenario.problem.concrete.n)


INPUT_EXTRAS = ("sup_rate", "sup_xhat", "sup_uhat", "jumps")
MAX_JUMPS = 100_000          # per step: more is a defect, not a plan


def input_labels(mr: int) -> tuple[str, ...]:
    return topic_labels(ABSTRACT_INPUT, mr) + INPUT_EXTRAS


def input_message(t: float, uhat: np.ndarray, rate: np.ndarray, bound: IntervalBound, jumps: int) -> bytes:
    """abstract/input of step k (layout in the module docstring)."""
    extras = [bound.rate, bound.xhat, bound.uhat, float(jumps)]
    return joint_state(t, np.concatenate([uhat, extras]), input_labels(uhat.size),
                       np.concatenate([rate, np.zeros(len(INPUT_EXTRAS))]))


@dataclass(frozen=True)
class AbstractInput:
    uhat: np.ndarray
    rate: np.ndarray
    bound: IntervalBound
    jumps: int


def parse_input(msg: JointSample, mr: int, topic: str) -> AbstractInput:
    """abstract/input as the planner publishes it, else a MessageError naming the defect."""
    want = list(input_labels(mr))
    if msg.name != want:
        raise MessageError(f"{topic}: expected the labels {want}, got {msg.name}")
    pos, vel = msg.position, msg.velocity
    if pos.size != len(want) or vel.size != len(want):
        raise MessageError(f"{topic}: position and velocity must have {len(want)} entries (one per label), got "
                           f"{pos.size} and {vel.size}")
    uhat, rate = pos[:mr], vel[:mr]
    if not (np.isfinite(uhat).all() and np.isfinite(rate).all()):
        raise MessageError(f"{topic}: û or dû/dt has non-finite entries: {uhat.tolist()}, {rate.tolist()}")
    sups, n = pos[mr:mr + 3].tolist(), float(pos[mr + 3])
    if not all(s >= 0 for s in sups):                        # (nan is not ≥ 0)
        raise MessageError(f"{topic}: {', '.join(INPUT_EXTRAS[:3])} must be ≥ 0 (or +inf: not bounded), got {sups}")
    if not (math.isfinite(n) and n == int(n) and 0 <= n <= MAX_JUMPS):
        raise MessageError(f"{topic}: jumps must be a whole number in [0, {MAX_JUMPS}], got {n!r}")
    return AbstractInput(uhat, rate, IntervalBound(*sups), int(n))


# Jumps of û are announced on abstract/jumps, one message per step that has jumps (stamp t_k), holding
# every jump in (t_{k-1}, t_k]: for each, [τ, û(τ⁻)…, û(τ⁺)…, x̂(τ)…] in `position`, labelled in `name`.

def jumps_message(t: float, jumps: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]) -> bytes:
    values: list[float] = []
    names: list[str] = []
    for j, (tau, um, up, xh) in enumerate(jumps):
        names += [f"jump{j}.tau"] + [f"jump{j}.{n}" for n in labels("uhat_minus", um.size) +
                                     labels("uhat_plus", up.size) + labels("xhat", xh.size)]
        values += [tau, *um, *up, *xh]
    return joint_state(t, np.asarray(values), names)


def parse_jumps(msg: JointSample, mr: int, nr: int, topic: str) -> list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]:
    values = msg.position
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


