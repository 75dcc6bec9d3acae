"""`gaas topic list | echo | hz` and `gaas node list` for machines without ros2cli (any message type)."""

from __future__ import annotations

import csv
import io
import sys
import time
from collections import deque

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ..core.errors import InputError
from .introspection import flatten, to_plain, to_yaml
from .message_types import message_class

# At least, quiet for, at most (s): FastDDS re-announces participants every ~3 s, so a graph that has
# been quiet for less than that may still be missing a participant whose first announcement was lost.
DISCOVERY = (2.0, 3.5, 12.0)


class _Session:
    def __enter__(self):
        rclpy.init()
        self.node = rclpy.create_node(f"gaas_cli_{int(time.time() * 1000) % 100000}")
        return self.node

    def __exit__(self, *exc):
        self.node.destroy_node()
        rclpy.try_shutdown()
        return False


def _settle(node) -> None:
    """Spin until the graph (nodes and topics) has not changed for a while."""
    least, quiet, most = DISCOVERY
    start = changed = time.monotonic()
    last = None
    while True:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = time.monotonic()
        seen = (tuple(sorted(node.get_node_names_and_namespaces())), tuple(sorted(node.get_topic_names_and_types())))
        if seen != last:
            last, changed = seen, now
        if now - start >= most or (now - start >= least and now - changed >= quiet):
            return


def topic_list(show_types: bool = False) -> str:
    with _Session() as node:
        _settle(node)
        names = sorted(node.get_topic_names_and_types())
        return "\n".join(f"{n} [{', '.join(t)}]" if show_types else n for n, t in names)


def node_list() -> str:
    """Nodes from the graph, joined with the nodes behind every topic endpoint (discovered more reliably)."""
    with _Session() as node:
        _settle(node)
        me = node.get_name()
        names = {(n, ns) for n, ns in node.get_node_names_and_namespaces()}
        for topic, _ in node.get_topic_names_and_types():
            for info in node.get_publishers_info_by_topic(topic) + node.get_subscriptions_info_by_topic(topic):
                if info.node_name and not info.node_name.startswith("_"):
                    names.add((info.node_name, info.node_namespace))
        return "\n".join(sorted({f"{ns.rstrip('/')}/{n}" for n, ns in names if n != me}))


def _subscribe(node, topic: str, callback, wait: float):
    full = node.resolve_topic_name(topic)
    end = time.monotonic() + wait
    while True:
        types = dict(node.get_topic_names_and_types()).get(full)
        if types:
            break
        if time.monotonic() > end:
            raise InputError(f"topic {full}: not published (waited {wait:g} s; `gaas topic list` shows what is)")
        rclpy.spin_once(node, timeout_sec=0.05)
    offered = [i.qos_profile for i in node.get_publishers_info_by_topic(full)]
    durable = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    reliable = bool(offered) and all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE)
    sub = node.create_subscription(message_class(types[0]), full, callback, qos)
    while sub.get_publisher_count() < 1:          # matched, so a measurement window starts with data flowing
        if time.monotonic() > end:
            raise InputError(f"topic {full}: no publisher matched within {wait:g} s")
        rclpy.spin_once(node, timeout_sec=0.05)
    return sub, types[0]


def echo(topic: str, once: bool = False, as_csv: bool = False, count: int | None = None,
         wait: float = 10.0, timeout: float | None = None, out=sys.stdout) -> int:
    """Print messages as YAML (`---` separated) or CSV rows; returns how many were printed."""
    seen = {"n": 0, "header": False}

    def show(msg) -> None:
        plain = to_plain(msg)
        if as_csv:
            row = flatten(plain)
            buf = io.StringIO()
            w = csv.writer(buf)
            if not seen["header"]:
                w.writerow(row.keys())
                seen["header"] = True
            w.writerow(row.values())
            out.write(buf.getvalue())
        else:
            out.write(to_yaml(plain) + "\n---\n")
        out.flush()
        seen["n"] += 1

    limit = 1 if once else count
    with _Session() as node:
        _subscribe(node, topic, show, wait)
        end = None if timeout is None else time.monotonic() + timeout
        while limit is None or seen["n"] < limit:
            rclpy.spin_once(node, timeout_sec=0.1)
            if end is not None and time.monotonic() > end:
                break
    return seen["n"]


class RateWindow:
    """The arrival times of one reporting window, at most `capacity` of them (the newest).

    Memory stays bounded however long `gaas topic hz` runs and however fast the topic is; above
    `capacity` messages per window the statistics cover the newest `capacity` arrivals.
    """

    def __init__(self, capacity: int = 10_000) -> None:
        if capacity < 2:
            raise ValueError(f"a rate needs at least two arrivals per window, capacity {capacity}")
        self.stamps: deque[float] = deque(maxlen=capacity)

    def add(self, stamp: float) -> None:
        self.stamps.append(stamp)

    def report(self) -> str:
        """The rate line for the window so far, then start a new window."""
        recent = list(self.stamps)
        self.stamps.clear()
        if len(recent) < 2:
            return "no new messages\n"
        gaps = [b - a for a, b in zip(recent, recent[1:])]
        mean = sum(gaps) / len(gaps)
        return (f"average rate: {1 / mean:.3f}\n\tmin: {min(gaps):.6f}s max: {max(gaps):.6f}s "
                f"window: {len(recent)}\n")


def hz(topic: str, window: float = 1.0, reports: int | None = None, wait: float = 10.0, out=sys.stdout,
       capacity: int = 10_000) -> None:
    """Average rate over successive windows of `window` seconds, like `ros2 topic hz`."""
    rates = RateWindow(capacity)
    with _Session() as node:
        _subscribe(node, topic, lambda _m: rates.add(time.monotonic()), wait)
        done = 0
        start = time.monotonic()
        while reports is None or done < reports:
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() - start >= window:
                out.write(rates.report())
                out.flush()
                start = time.monotonic()
                done += 1
