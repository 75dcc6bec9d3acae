"""QoS of the control loop: reliable, transient-local, keep-last(depth).

Publishers and subscribers both use it: transient-local lets a subscriber that matches late (the
recorder, the interface at start-up) still receive the first messages, so no step is lost while
discovery completes. A publisher that wants to reach these nodes must offer transient-local too.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def control_qos(depth: int) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)

