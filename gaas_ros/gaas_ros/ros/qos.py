"""QoS of the control loop.

Lockstep: reliable, transient-local, keep-all. Publishers and subscribers both use it: transient-local
lets a subscriber that matches late (the recorder, the interface at start-up) still receive the first
messages, so no step is lost while discovery completes. A publisher that wants to reach these nodes
must offer transient-local too. Keep-all, because a keep-last(depth) writer overwrites what a slow
reader has not acknowledged yet: a reader that falls more than `depth` samples behind (a stall, SIGSTOP)
loses the overwritten ones. A keep-all writer holds them; once its history is full (FastDDS: 5000 samples)
publishing fails, and GaasNode's publish waits for the reader instead (the loop is paced by the slowest reader).
Realtime: best-effort, volatile, keep-last(depth) (the sensor-data profile). The loop uses the latest sample; a lost
one is replaced by the next a period later, where reliable delivery would hold the newer samples
back until the lost one is repaired (FastDDS repairs at its heartbeat period: docs/failures.md,
tests/ros/test_netns.py).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def control_qos(depth: int, mode: str = "lockstep") -> QoSProfile:
    if mode == "realtime":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)

