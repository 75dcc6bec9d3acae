"""QoS of the control loop, keep-last(depth).

Lockstep: reliable, transient-local. Publishers and subscribers both use it: transient-local lets a
subscriber that matches late (the recorder, the interface at start-up) still receive the first
messages, so no step is lost while discovery completes. A publisher that wants to reach these nodes
must offer transient-local too.
Realtime: best-effort, volatile (the sensor-data profile). The loop uses the latest sample; a lost
one is replaced by the next a period later, where reliable delivery would hold the newer samples
back until the lost one is repaired (FastDDS repairs at its heartbeat period, seconds: measured
across network namespaces with 5 % loss, tests/ros/test_netns.py).
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def control_qos(depth: int, mode: str = "lockstep") -> QoSProfile:
    if mode == "realtime":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)

