"""The floor for the lockstep loop: three minimal rclpy relay processes passing a JointState around.

Run as `python -m bench.ring relay IN OUT LOOP` (a relay) or imported (the driver is node 0 of the
ring). Same QoS as the control loop, one node per process, subscription callbacks, spun by rclpy's
SingleThreadedExecutor (loop "standard") or by the nodes' lean loop (loop "lean", ros/compat/lean.py).
"""

from __future__ import annotations

import subprocess
import sys
import time

from .common import domain, pct, ros_env


def relay(topic_in: str, topic_out: str, loop: str, mode: str) -> None:
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from gaas_ros.ros.compat.lean import spin_loop
    from gaas_ros.ros.qos import control_qos

    rclpy.init()
    node = rclpy.create_node(f"relay_{topic_out.strip('/')}")
    pub = node.create_publisher(JointState, topic_out, control_qos(100, mode))
    node.create_subscription(JointState, topic_in, pub.publish, control_qos(100, mode))
    ex = spin_loop(node, SingleThreadedExecutor(), loop)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:                # rclpy's SIGINT handler shut the context down inside the executor's wait
        if rclpy.ok():
            raise
    finally:
        if hasattr(ex, "close"):
            ex.close()
        node.destroy_node()
        rclpy.try_shutdown()


def run_ring(steps: int, period: float = 0.0, loop: str = "standard", hops: int = 3,
             mode: str = "lockstep") -> dict[str, float]:
    """Driver publishes r0, relays r0→r1, r1→r2, …, driver receives r{hops−1} and publishes the next
    step (at once, or at the next multiple of `period`: a paced ring for realtime latency), with the
    control loop's QoS for `mode`."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from gaas_ros.ros.compat.lean import spin_loop
    from gaas_ros.ros.qos import control_qos

    d = domain()
    procs = [subprocess.Popen([sys.executable, "-m", "bench.ring", "relay", a, b, loop, mode], env=ros_env(d))
             for a, b in ((f"/r{i}", f"/r{i + 1}") for i in range(hops - 1))]
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=d)
    node = rclpy.create_node("ring_driver", context=ctx)
    pub = node.create_publisher(JointState, "/r0", control_qos(100, mode))
    times: list[float] = []
    state = {"k": 0, "sent": 0.0}

    def send() -> None:
        msg = JointState()
        msg.header.stamp.sec = state["k"]
        msg.position = [float(state["k"]), 0.0]
        state["sent"] = time.perf_counter()
        pub.publish(msg)

    def back(_msg) -> None:
        times.append(time.perf_counter() - state["sent"])
        state["k"] += 1
        if state["k"] < steps:
            if period:
                while time.perf_counter() < state["start"] + state["k"] * period:
                    time.sleep(min(1e-4, period / 10))
            send()

    node.create_subscription(JointState, f"/r{hops - 1}", back, control_qos(100, mode))
    ex = spin_loop(node, SingleThreadedExecutor(context=ctx), loop)
    try:
        end = time.monotonic() + 30
        while pub.get_subscription_count() < 1 or node.count_publishers(f"/r{hops - 1}") < 1:
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > end:
                raise RuntimeError("ring relays did not match")
        time.sleep(0.5)
        start = state["start"] = time.perf_counter()
        send()
        while state["k"] < steps:
            ex.spin_once(timeout_sec=1.0)
        wall = time.perf_counter() - start
    finally:
        for p in procs:
            p.send_signal(2)
            p.wait(10)
        if hasattr(ex, "close"):
            ex.close()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return {"steps_per_s": steps / wall, "p50_ms": pct(times, 50) * 1e3, "p99_ms": pct(times, 99) * 1e3}


if __name__ == "__main__":
    if sys.argv[1] == "relay":
        relay(*sys.argv[2:6])
