"""A control-loop publisher: rclpy's own, wrapped (never patched), counting what it sends for the run report,
and waiting while a keep-all history is full instead of failing (lockstep loses nothing: ros/qos.py)."""

from __future__ import annotations

import time
from collections import Counter
from typing import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import HistoryPolicy, QoSProfile

from .compat.rcl_error import RCLError
from .timeouts import ACK_TIMEOUT, DELIVER_TIMEOUT


class LoopPublisher:
    """`publish` counts each message sent into `counts[topic]`; every other attribute is the rclpy publisher's."""

    def __init__(self, node: Node, msg_type: type, topic: str, qos: QoSProfile, counts: Counter[str],
                 stopping: Callable[[], bool]) -> None:
        self.publisher: Publisher = node.create_publisher(msg_type, topic, qos)
        self.node, self.counts, self.stopping = node, counts, stopping
        self.keeps_all = qos.history == HistoryPolicy.KEEP_ALL

    def __getattr__(self, name: str):
        return getattr(self.publisher, name)

    def publish(self, msg) -> None:
        try:
            self.publisher.publish(msg)
        except RCLError:
            if not self.keeps_all:
                raise
            if not self._send_when_acknowledged(msg):
                return                                  # stopping: not sent, so not counted
        self.counts[self.publisher.topic_name] += 1

    def _send_when_acknowledged(self, msg: object) -> bool:
        """Lockstep, keep-all (ros/qos.py): a reliable reader has not acknowledged a full history (FastDDS
        blocks 100 ms per attempt, then fails). Retry until it has; False if told to stop first."""
        topic, log = self.publisher.topic_name, self.node.get_logger()
        blocked = time.monotonic()
        log.warning(f"{topic}: a reliable reader (the recorder?) has not acknowledged a full history; waiting for it "
                    "(lockstep loses nothing)")
        while True:
            if self.stopping() or not rclpy.ok():
                log.error(f"{topic}: history still full at shutdown; message not sent")
                return False
            time.sleep(0.01)
            try:
                self.publisher.publish(msg)
                break
            except RCLError:
                pass
        log.info(f"{topic}: the reader caught up after {time.monotonic() - blocked:.1f} s")
        return True


def unacknowledged(node: Node, hurry: Callable[[], bool]) -> list[str]:
    """Wait until every reliable reader acknowledged what `node` published (at most DELIVER_TIMEOUT, or
    ACK_TIMEOUT in a hurry); the topics still unacknowledged then. A writer destroyed with a sample in
    repair loses it (the last messages of a run would go unrecorded). A reader that died without leaving
    (kill -9) never acknowledges: its topic is named, after the wait. Only keep-all writers are waited on
    (lockstep: every sample counts); a keep-last one (realtime /diagnostics, /parameter_events) replaces what a
    slow reader has not taken anyway, and a stalled reader must not hold the exit."""
    start, late, said = time.monotonic(), [], False
    for pub in node.publishers:
        if pub.qos_profile.history != HistoryPolicy.KEEP_ALL:
            continue
        while True:
            left = start + (ACK_TIMEOUT if hurry() else DELIVER_TIMEOUT) - time.monotonic()
            try:
                if pub.wait_for_all_acked(Duration(nanoseconds=int(min(max(left, 0.0), 0.25) * 1e9))):
                    break
            except RCLError:    # the context is shut down: nothing more can be delivered
                left = 0.0
            if left <= 0.0:
                late.append(pub.topic_name)
                break
            if not said and time.monotonic() - start > 1.0:
                said = True
                node.get_logger().info(f"waiting for readers to acknowledge {pub.topic_name} "
                                       "(SIGTERM or a second Ctrl-C: stop waiting)")
    return late
