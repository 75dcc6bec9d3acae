"""A lean spin loop: one rcl wait set over the node's subscriptions and timers, messages taken and
dispatched directly.

Limitation: rclpy's SingleThreadedExecutor rebuilds its wait set and generators on every wake (~0.4 ms of CPU
    per pass), more than a lockstep step's own work.
Upstream: ros2/rclpy#1389 (an EventsExecutor for rclpy; experimental from Kilted, not in Jazzy).
Remove when: the events executor is in the distro we run on and measures as cheap (bench/fanout.py).
Drift test: tests/ros/test_lean.py

It uses rclpy's internals (`rclpy._rclpy_pybind11.WaitSet`, entity handles, `take_message`, `call_timer`);
the drift test fails loudly if an rclpy upgrade changes them. Every `SERVICE_PERIOD` the standard executor runs once, so parameter services and
anything else the node owns keep working; while messages stream in, every `STREAMING_SERVICE_PERIOD`
(a pass of the standard executor is costly in CPU: docs/ros2.md).
"""

from __future__ import annotations

import time

from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node

from ..options import EXECUTORS  # noqa: F401  (the spin loops this module makes)
from .rcl_take import call_back, guard_of

SERVICE_PERIOD = 0.02    # seconds between standard-executor passes (services, events: the peers' certificate_id
                         # requests at start-up wait for one, and each pass runs one callback)
STREAMING_SERVICE_PERIOD = 0.1    # ... when a message came since the last pass (the loop is running)


def spin_loop(node: Node, executor: SingleThreadedExecutor, kind: str,
              drain: bool = False) -> "LeanLoop | SingleThreadedExecutor":
    """The loop that spins `node` (both have spin_once): the lean loop, or rclpy's executor itself. `drain`:
    the lean loop takes every sample waiting on a ready subscription, not one per wake (the recorder)."""
    executor.add_node(node)
    return executor if kind == "standard" else LeanLoop(node, executor, drain)


class LeanLoop:
    def __init__(self, node: Node, fallback: SingleThreadedExecutor, drain: bool = False) -> None:
        self.node, self.fallback, self.drain = node, fallback, drain
        self.context = node.context
        self.next_service = 0.0
        self.streaming = False               # a subscription delivered since the last standard-executor pass
        self.waitsets: dict[tuple[int, int], object] = {}    # one rcl wait set per entity count, reused

    def spin_once(self, timeout_sec: float) -> None:
        now = time.monotonic()
        if now >= self.next_service:
            self.next_service = now + (STREAMING_SERVICE_PERIOD if self.streaming else SERVICE_PERIOD)
            self.streaming = False
            self.fallback.spin_once(timeout_sec=0)
        subs = list(self.node.subscriptions)
        timers = list(self.node.timers)      # a canceled timer is never ready (rcl_wait skips it)
        if not subs and all(t.is_canceled() for t in timers):     # a managed node before its activation:
            self.fallback.spin_once(timeout_sec=timeout_sec)      # only services to serve
            return
        key = (len(subs), len(timers))
        ws = self.waitsets.get(key)
        if ws is None:
            ws = self.waitsets[key] = _rclpy.WaitSet(len(subs), 0, len(timers), 0, 0, 0, self.context.handle)
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        for t in timers:
            ws.add_timer(t.handle)
        ws.wait(int(timeout_sec * 1e9))
        ready_subs = ws.get_ready_entities("subscription")
        ready_timers = ws.get_ready_entities("timer")
        self.streaming = self.streaming or bool(ready_subs)
        for t in timers:
            if t.handle.pointer in ready_timers and t.handle.is_timer_ready():
                t.handle.call_timer()
                t.callback()
        for s in subs:
            if s.handle.pointer in ready_subs:
                guard = guard_of(s)
                if guard is not None:        # a control-loop topic: only the expected publisher's samples
                    guard.deliver()
                    continue
                while (taken := s.handle.take_message(s.msg_type, s.raw)) is not None:
                    call_back(s, *taken)
                    if not self.drain:
                        break

    def close(self) -> None:
        for ws in self.waitsets.values():
            ws.destroy_when_not_in_use()
        self.waitsets.clear()
