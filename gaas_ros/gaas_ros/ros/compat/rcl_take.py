"""Taking a sample with its publisher's GID, and the executor that takes guarded subscriptions that way.

Limitation: rclpy's take (Jazzy) leaves the publisher GID out of the message info, and a guard (ros/provenance.py)
    needs it to tell the expected publisher from a foreign one. Here rcl's own `rcl_take_serialized_message` is
    called through ctypes on the library rclpy loaded, into rcl's structures (rmw_message_info_t,
    rcutils_uint8_array_t); `GuardedExecutor` overrides rclpy's private `_take_subscription` to route a
    guarded subscription's take here.
Upstream: ros2/rclpy#1465 (MessageInfo.publisher_gid, merged in ros2/rclpy#1466 for Rolling, 2025).
Remove when: the distro's rclpy has `MessageInfo.publisher_gid` (`HAS_PUBLISHER_GID` detects it; then a raw take
    with its info gives the GID without ctypes).
Drift test: tests/ros/test_provenance.py
"""

from __future__ import annotations

import ctypes
import weakref
from typing import TYPE_CHECKING

from rclpy.executors import SingleThreadedExecutor
from rclpy.subscription import Subscription

if TYPE_CHECKING:
    from ..provenance import Guard

GID_SIZE = 16                 # RMW_GID_STORAGE_SIZE (rmw/types.h, Jazzy)
TAKE_FAILED = 401             # RCL_RET_SUBSCRIPTION_TAKE_FAILED: nothing to take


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


def _has_publisher_gid() -> bool:
    try:
        from rclpy.type_support import MessageInfo   # noqa: F401  (a TypedDict: publisher_gid is one of its keys)
    except ImportError:
        return False
    return "publisher_gid" in getattr(MessageInfo, "__annotations__", {})


HAS_PUBLISHER_GID = _has_publisher_gid()


class SerializedTaker:
    """One subscription's takes, with the publisher GID in the message info."""

    def __init__(self, sub: Subscription) -> None:
        self.sub = sub
        self.buffer: _Bytes | None = None

    def take(self) -> tuple[bytes, _MessageInfo] | None:
        """(CDR bytes, rmw message info) of the next sample, or None."""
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

    def close(self) -> None:
        if self.buffer is not None and _RCL is not None:
            _RCL.fini(ctypes.byref(self.buffer))
            self.buffer = None


_GUARDS: "weakref.WeakKeyDictionary[Subscription, Guard]" = weakref.WeakKeyDictionary()   # rclpy's objects untouched


def guard_of(sub: Subscription) -> Guard | None:
    return _GUARDS.get(sub)


def call_back(sub: Subscription, msg: object, info: dict[str, int]) -> None:
    """Call `sub`'s callback as rclpy would: with the message, and the message info if it takes one."""
    if sub._callback_type is Subscription.CallbackType.MessageOnly:
        sub.callback(msg)
    else:
        sub.callback(msg, info)


def info_dict(info: _MessageInfo) -> dict[str, int]:
    """rmw_message_info_t as rclpy's take gives it."""
    return {"source_timestamp": info.source_timestamp, "received_timestamp": info.received_timestamp,
            "publication_sequence_number": info.publication_sequence_number,
            "reception_sequence_number": info.reception_sequence_number}


def register(sub: Subscription, guard: Guard) -> None:
    _GUARDS[sub] = guard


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
