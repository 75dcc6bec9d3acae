"""Recorder throughput: messages written with no loss against the rate published, and bytes per message."""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .common import Row, domain, ros_env


def bench(quick: bool) -> list[Row]:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from gaas_ros.bag.reader import records
    from gaas_ros.ros.qos import control_qos

    n = 5000 if quick else 20000
    d = domain()
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "rate.mcap"
        rec = subprocess.Popen([sys.executable, "-m", "gaas_ros.bag.recorder", "/load:sensor_msgs/msg/JointState",
                                "-o", str(bag)], env=ros_env(d), stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        ctx = rclpy.Context()
        rclpy.init(context=ctx, domain_id=d)
        node = rclpy.create_node("load", context=ctx)
        pub = node.create_publisher(JointState, "/load", control_qos(n))
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        end = time.monotonic() + 30
        while pub.get_subscription_count() < 1 and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        msg = JointState()
        msg.position = [1.0, 2.0]
        start = time.perf_counter()
        for k in range(n):
            msg.header.stamp.sec = k
            pub.publish(msg)
        published = n / (time.perf_counter() - start)
        time.sleep(2.0)
        rec.send_signal(2)
        rec.wait(60)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        got = [r.log_time for r in records(bag)]
        size = bag.stat().st_size
    span = (got[-1] - got[0]) / 1e9 if len(got) > 1 else float("nan")
    return [Row(f"recorder, {n} JointState messages", f"{len(got)} recorded ({len(got) / span:,.0f} msg/s), "
                f"{size / max(len(got), 1):.1f} B/message with zstd",
                f"published at {published:,.0f} msg/s", f"{len(got) / n:.3f} recorded/published",
                "no loss")]
