"""Who published a sample: only the expected node drives the loop.

A control-loop subscription is guarded: its samples are used only from the publisher that should send
them, identified through the ROS graph (node name and namespace) and pinned by the publisher GID of its
first sample. Every other publisher on the topic is reported once (an ERROR on /diagnostics with its node
and GID) and its samples are dropped before they are parsed. Threat model: a process on the same host
and domain that publishes by mistake (a second planner, a test injector, a bag replayed onto the loop).
It does not stop a process that impersonates the node before the node starts; that needs DDS Security,
which the FastDDS of these wheels is built without (docs/failures.md).

rclpy's take leaves the publisher GID out of the message info, so a guarded subscription is taken here
with rcl's own `rcl_take_serialized_message` (ctypes, on the library rclpy loaded) and deserialized by
rclpy. Both spin loops take through `deliver`: the lean loop (ros/lean.py) and `GuardedExecutor`.
tests/ros/test_provenance.py fails loudly if the rcl structures change.
"""

from __future__ import annotations

import ctypes
import time
import weakref
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription

from .names import node_of

GID_SIZE = 16                 # RMW_GID_STORAGE_SIZE (rmw/types.h, Jazzy)
TAKE_FAILED = 401             # RCL_RET_SUBSCRIPTION_TAKE_FAILED: nothing to take
UNNAMED_TIMEOUT = 30.0        # s: before the pin, a sample whose publisher the graph cannot name is refused after this


class _Allocator(ctypes.Structure):
    _fields_ = [("allocate", ctypes.c_void_p), ("deallocate", ctypes.c_void_p), ("reallocate", ctypes.c_void_p),
                ("zero_allocate", ctypes.c_void_p), ("state", ctypes.c_void_p)]


class _Bytes(ctypes.Structure):         # rcutils_uint8_array_t = rcl_serialized_message_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("buffer_length", ctypes.c_size_t),
                ("buffer_capacity", ctypes.c_size_t), ("allocator", _Allocator)]


class _MessageInfo(ctypes.Structure):   # rmw_message_info_t
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64), ("reception_sequence_number", ctypes.c_uint64),
                ("implementation_identifier", ctypes.c_char_p), ("gid", ctypes.c_uint8 * GID_SIZE),
                ("from_intra_process", ctypes.c_bool)]


def _loaded(name: str) -> ctypes.CDLL:
    """A library rclpy has loaded (its path from /proc/self/maps: the wheels keep it outside the search path)."""
    with open("/proc/self/maps") as maps:
        for line in maps:
            path = line.split()[-1]
            if path.rsplit("/", 1)[-1].startswith(name + ".so"):
                return ctypes.CDLL(path)
    raise RuntimeError(f"{name} is not loaded: import rclpy first")


class _Rcl:
    def __init__(self) -> None:
        rcl, rcutils = _loaded("librcl"), _loaded("librcutils")
        self.take = rcl.rcl_take_serialized_message
        self.take.argtypes = [ctypes.c_void_p, ctypes.POINTER(_Bytes), ctypes.POINTER(_MessageInfo), ctypes.c_void_p]
        self.take.restype = ctypes.c_int
        self.reset_error = rcutils.rcutils_reset_error
        rcutils.rcutils_get_default_allocator.restype = _Allocator
        self.allocator = rcutils.rcutils_get_default_allocator()
        self.init = rcutils.rcutils_uint8_array_init
        self.init.argtypes = [ctypes.POINTER(_Bytes), ctypes.c_size_t, ctypes.POINTER(_Allocator)]
        self.fini = rcutils.rcutils_uint8_array_fini
        self.fini.argtypes = [ctypes.POINTER(_Bytes)]


_RCL: _Rcl | None = None


def gid_text(gid: bytes) -> str:
    return ".".join(f"{b:02x}" for b in gid)


@dataclass
class Guard:
    """The accepted publisher of one subscription: the node `expected` (its fully qualified name), pinned to
    the GID of its first sample."""
    sub: Subscription
    expected: str
    report: Callable[[str, str, bytes], None]          # (topic, publisher node or "", GID): once per publisher
    drop: Callable[[], None]                           # one refused sample
    graph: Callable[[str], dict[bytes, str]]           # topic → {GID: node} of its publishers
    pinned: bytes | None = None
    refused: set[bytes] = field(default_factory=set)
    unreported: dict[bytes, float] = field(default_factory=dict)   # refused, not named yet: GID → since
    held: deque = field(default_factory=deque)         # before the pin: samples whose publisher is not named yet
    since: float | None = None                         # when the oldest held sample came
    buffer: _Bytes | None = None

    def take(self) -> tuple[bytes, _MessageInfo] | None:
        global _RCL
        if _RCL is None:
            _RCL = _Rcl()
        if self.buffer is None:
            self.buffer = _Bytes()
            if _RCL.init(ctypes.byref(self.buffer), 256, ctypes.byref(_RCL.allocator)) != 0:
                raise RuntimeError("rcutils_uint8_array_init failed")
        info = _MessageInfo()
        with self.sub.handle:
            ret = _RCL.take(self.sub.handle.pointer, ctypes.byref(self.buffer), ctypes.byref(info), None)
        if ret == TAKE_FAILED:
            _RCL.reset_error()
            return None
        if ret != 0:
            _RCL.reset_error()
            raise RuntimeError(f"{self.sub.topic_name}: rcl_take_serialized_message returned {ret}")
        return ctypes.string_at(self.buffer.buffer, self.buffer.buffer_length), info

    def receive(self) -> None:
        """Take one sample into the queue (release() hands it on)."""
        taken = self.take()
        if taken is not None:
            self.held.append(taken)
            self.since = self.since or time.monotonic()

    def deliver(self) -> None:
        self.receive()
        self.release()

    def release(self) -> None:
        """Samples in the order they came: used while from the pinned publisher, dropped when foreign; before
        the pin, kept until the graph names their publisher (at most UNNAMED_TIMEOUT)."""
        while self.held:
            data, info = self.held[0]
            gid = bytes(info.gid)
            verdict = self.verdict(gid)
            if verdict is None:
                return
            self.held.popleft()
            self.since = time.monotonic() if self.held else None
            if verdict:
                self.dispatch(data, info)

    def verdict(self, gid: bytes) -> bool | None:
        """True: the expected publisher's; False: foreign (refused); None: not known yet."""
        if gid == self.pinned:
            return True
        if gid in self.refused:
            self.drop()
            return False
        node = self.graph(self.sub.topic_name).get(gid, "")
        if self.pinned is None and node == self.expected:
            self.pinned = gid
            return True
        if self.pinned is None and not node and time.monotonic() - (self.since or 0.0) < UNNAMED_TIMEOUT:
            return None
        self.refused.add(gid)
        self.drop()
        if node:
            self.report(self.sub.topic_name, node, gid)
        else:                  # refused at once; reported once the graph names it (report_unnamed)
            self.unreported[gid] = time.monotonic()
        return False

    def report_unnamed(self) -> None:
        """Report each refused publisher once the graph names it, or unnamed after UNNAMED_TIMEOUT."""
        names = self.graph(self.sub.topic_name)
        for gid, since in list(self.unreported.items()):
            if gid in names or time.monotonic() - since > UNNAMED_TIMEOUT:
                del self.unreported[gid]
                self.report(self.sub.topic_name, names.get(gid, ""), gid)

    def tick(self) -> None:
        """Periodically: held samples whose publisher the graph has named since, and pending reports."""
        if self.held:
            self.release()
        if self.unreported:
            self.report_unnamed()

    def dispatch(self, data: bytes, info: _MessageInfo) -> None:
        msg = data if self.sub.raw else deserialize_message(data, self.sub.msg_type)
        if self.sub._callback_type is Subscription.CallbackType.MessageOnly:
            self.sub.callback(msg)
        else:
            self.sub.callback(msg, {"source_timestamp": info.source_timestamp,
                                    "received_timestamp": info.received_timestamp,
                                    "publication_sequence_number": info.publication_sequence_number,
                                    "reception_sequence_number": info.reception_sequence_number})

    def close(self) -> None:
        if self.buffer is not None and _RCL is not None:
            _RCL.fini(ctypes.byref(self.buffer))
            self.buffer = None


_GUARDS: "weakref.WeakKeyDictionary[Subscription, Guard]" = weakref.WeakKeyDictionary()   # rclpy's objects stay untouched


def guard_of(sub: Subscription) -> Guard | None:
    return _GUARDS.get(sub)


class SourceGuards:
    """A node's guarded loop subscriptions: each topic's samples only from the node of this namespace that should
    publish them. `on_foreign(topic, node, gid)` is told once per foreign publisher, `on_drop()` per sample refused."""

    def __init__(self, node, on_foreign: Callable[[str, str, bytes], None], on_drop: Callable[[], None]) -> None:
        self.node, self.on_foreign, self.on_drop = node, on_foreign, on_drop
        self.guards: list[Guard] = []

    def guard(self, sub: Subscription, publisher: str) -> None:
        expected = f"{self.node.get_namespace().rstrip('/')}/{publisher}"
        _GUARDS[sub] = guard = Guard(sub, expected, self.on_foreign, self.on_drop, self.publisher_nodes)
        self.guards.append(guard)
        if len(self.guards) == 1:     # what waits for the graph to name a publisher
            self.node.create_timer(0.05, lambda: [g.tick() for g in self.guards],
                                   clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publisher_nodes(self, topic: str) -> dict[bytes, str]:
        """The publishers of `topic` the graph names (DDS knows an endpoint before its node's name arrives)."""
        return {bytes(i.endpoint_gid): node_of(i)
                for i in self.node.get_publishers_info_by_topic(topic) if i.node_name != "_NODE_NAME_UNKNOWN_"}

    def close(self) -> None:
        for guard in self.guards:
            guard.close()


class GuardedExecutor(SingleThreadedExecutor):
    """rclpy's executor, taking a guarded subscription's samples through its Guard."""

    def _take_subscription(self, sub):
        guard = guard_of(sub)
        if guard is None:
            return super()._take_subscription(sub)
        guard.receive()

        async def _execute() -> None:
            guard.release()
        return _execute
