"""Who published a sample: only the expected node drives the loop.

A control-loop subscription is guarded: its samples are used only from the publisher that should send
them, identified through the ROS graph (node name and namespace) and pinned by the publisher GID of its
first sample. Every other publisher on the topic is reported once (an ERROR on /diagnostics with its node
and GID) and its samples are dropped before they are parsed. Threat model: a process on the same host
and domain that publishes by mistake (a second planner, a test injector, a bag replayed onto the loop).
It does not stop a process that impersonates the node before the node starts; that needs DDS Security,
which the FastDDS of these wheels is built without (docs/failures.md).

A guarded subscription's samples are taken with their publisher's GID (compat/rcl_take.py: rclpy's take
leaves it out) and deserialized by rclpy. Both spin loops take through `deliver`: the lean loop
(compat/lean.py) and `compat.rcl_take.GuardedExecutor`.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from rclpy.clock import Clock, ClockType
from rclpy.serialization import deserialize_message
from rclpy.subscription import Subscription

from .compat.rcl_take import SerializedTaker, call_back, info_dict, register
from .messages import ERROR, diagnostics, status
from .names import node_of
from .run_report import status_name

UNNAMED_TIMEOUT = 30.0        # s: before the pin, a sample whose publisher the graph cannot name is refused after this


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
    taker: SerializedTaker | None = None

    def receive(self) -> None:
        """Take one sample into the queue (release() hands it on)."""
        if self.taker is None:
            self.taker = SerializedTaker(self.sub)
        taken = self.taker.take()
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

    def dispatch(self, data: bytes, info) -> None:
        call_back(self.sub, data if self.sub.raw else deserialize_message(data, self.sub.msg_type), info_dict(info))

    def close(self) -> None:
        if self.taker is not None:
            self.taker.close()


class SourceGuards:
    """A GaasNode's guarded loop subscriptions: each topic's samples only from the node of this namespace that
    should publish them. A foreign publisher is reported once (ERROR, log and /diagnostics); `on_drop()` is told
    of each sample refused."""

    def __init__(self, node, on_drop: Callable[[], None]) -> None:
        self.node, self.on_drop = node, on_drop
        self.guards: list[Guard] = []

    def on_foreign(self, topic: str, node: str, gid: bytes) -> None:
        n = self.node
        who = f"node {node}" if node else "a publisher the ROS graph does not name"
        text = (f"{topic}: foreign publisher {who} (GID {gid_text(gid)}): its samples are refused; only the "
                "node that should publish them drives the loop")
        n.get_logger().error(text)
        n.pub_diag.publish(diagnostics(n.time_of(0), [status(status_name(n.get_name()), ERROR, text, {
            "rejected": n.rejected, "foreign_node": node, "foreign_gid": gid_text(gid)})]))

    def subscribe(self, msg_type: type, topic: str, callback: Callable[[bytes], None], qos, publisher: str,
                  refuse: bool) -> Subscription:
        """A raw subscription (the callback gets the sample's CDR bytes), guarded when `refuse`."""
        sub = self.node.create_subscription(msg_type, topic, callback, qos, raw=True)
        if refuse:
            self.guard(sub, publisher)
        return sub

    def guard(self, sub: Subscription, publisher: str) -> None:
        expected = f"{self.node.get_namespace().rstrip('/')}/{publisher}"
        guard = Guard(sub, expected, self.on_foreign, self.on_drop, self.publisher_nodes)
        register(sub, guard)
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
