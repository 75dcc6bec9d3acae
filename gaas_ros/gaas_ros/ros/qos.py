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

/diagnostics (diagnostics_qos) is reliable in both modes, so that a default subscriber (reliable, volatile,
as `ros2 topic echo` and rqt_robot_monitor make) receives it. Lockstep: the control loop's profile (every
status kept, a late recorder still gets the first ones). Realtime: reliable, volatile, keep-last(depth), as
diagnostic_updater publishes it; a keep-last writer replaces its oldest sample instead of waiting for a slow
reader, so a realtime node never blocks on one.
"""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .names import DIAGNOSTICS


def control_qos(depth: int, mode: str = "lockstep") -> QoSProfile:
    if mode == "realtime":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.VOLATILE)
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)



def diagnostics_qos(depth: int, mode: str = "lockstep") -> QoSProfile:
    if mode == "realtime":
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    return control_qos(depth, mode)


def offered_qos(topic: str, mode: str) -> QoSProfile:
    """What the nodes offer on `topic` (a resolved name) in `mode`."""
    return (diagnostics_qos if topic == DIAGNOSTICS else control_qos)(1, mode)
