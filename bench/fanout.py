"""The floor of the lockstep topic interface: the run's message graph with no computation.

Four minimal rclpy processes publish and take exactly what a lockstep step of the nodes does (the README's
topic table, lookahead 1, QoS of ros/qos.py, one node per process, the lean loop): the plant publishes
plant/state and /clock when u arrives; the planner publishes abstract/state and abstract/input for step
k + 1 when plant/state k arrives; the interface publishes plant/input, V_g and ‖y − ŷ‖ once it has plant/state
k and abstract k; a recorder takes all seven topics (raw). No message carries computed values and nothing is
checked: what this reaches is what the topic interface allows on this machine, whatever the nodes compute.

Run as `python -m bench.fanout ROLE STEPS` (planner, interface, recorder) or imported (the plant drives).
"""

from __future__ import annotations

import subprocess
import sys
import time

from .common import domain, ros_env

STATE, CLOCK, A_STATE, A_INPUT = "/plant/state", "/clock", "/abstract/state", "/abstract/input"
U, V, ERR = "/plant/input", "/interface/simulation_function", "/interface/output_error"
TOPICS = (STATE, CLOCK, A_STATE, A_INPUT, U, V, ERR)
WIDTH = {STATE: (2,), A_STATE: (1,), A_INPUT: (5, True), U: (1,)}    # case study 1: n = 2, n_r = m = m_r = 1


def _types():
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    return {STATE: JointState, CLOCK: Clock, A_STATE: JointState, A_INPUT: JointState, U: JointState,
            V: Float64, ERR: Float64}


def _joint(k: int, width: int, velocity: bool = False):
    """A JointState of the nodes' shape: `width` labelled entries (abstract/input has velocity too)."""
    from sensor_msgs.msg import JointState
    msg = JointState()
    msg.header.stamp.sec = k
    msg.name = [f"x[{i}]" for i in range(width)]
    msg.position = [float(k)] * width
    if velocity:
        msg.velocity = [0.0] * width
    return msg


def _spin(until, ex, batch: bool) -> None:
    """Spin until `until()`; `batch`: as the recorder does (bag/recorder.py), a pause after a wake."""
    from gaas_ros.bag.recorder import BATCH_PERIOD
    while not until():
        ex.spin_once(timeout_sec=0.5)
        if batch:
            time.sleep(BATCH_PERIOD)


def role(name: str, steps: int) -> None:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import Float64

    from gaas_ros.ros.compat.lean import spin_loop
    from gaas_ros.ros.qos import control_qos

    rclpy.init()
    node = rclpy.create_node(f"fanout_{name}")
    qos, types = control_qos(100), _types()
    pub = {t: node.create_publisher(types[t], t, qos) for t in
           {"planner": (A_STATE, A_INPUT), "interface": (U, V, ERR), "recorder": ()}[name]}
    seen = {t: -1 for t in TOPICS}

    def got(topic: str):
        def cb(msg) -> None:
            seen[topic] += 1
            if name == "planner":                       # lookahead 1: step k + 1 when plant/state k came
                for t in (A_STATE, A_INPUT):
                    pub[t].publish(_joint(seen[STATE] + 1, *WIDTH[t]))
            elif name == "interface" and min(seen[STATE], seen[A_STATE], seen[A_INPUT]) >= seen[U] + 1:
                k = seen[U] = seen[U] + 1
                pub[U].publish(_joint(k, *WIDTH[U]))
                pub[V].publish(Float64(data=float(k)))
                pub[ERR].publish(Float64(data=float(k)))
        return cb

    subs = {"planner": (STATE,), "interface": (STATE, A_STATE, A_INPUT), "recorder": TOPICS}[name]
    for t in subs:
        node.create_subscription(types[t], t, got(t), qos, raw=name == "recorder")
    ex = spin_loop(node, SingleThreadedExecutor(), "lean", drain=name == "recorder")
    if name == "planner":                               # abstract 0 before the plant starts
        for t in (A_STATE, A_INPUT):
            pub[t].publish(_joint(0, *WIDTH[t]))
    _spin(lambda: min(seen[t] for t in {"planner": (STATE,), "interface": (U,), "recorder": TOPICS}[name])
          >= steps - 1, ex, name == "recorder")
    for p in pub.values():                              # every reader has what it needs before we go
        p.wait_for_all_acked(Duration(seconds=10))
    ex.close()
    node.destroy_node()
    rclpy.try_shutdown()


def run_fanout(steps: int) -> dict[str, float]:
    """The plant's side: steps/s of the whole graph, from the plant's first publish to its last u."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from gaas_ros.ros.compat.lean import spin_loop
    from gaas_ros.ros.qos import control_qos

    d = domain()
    procs = [subprocess.Popen([sys.executable, "-m", "bench.fanout", r, str(steps)], env=ros_env(d))
             for r in ("recorder", "planner", "interface")]
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=d)
    node = rclpy.create_node("fanout_plant", context=ctx)
    qos, types = control_qos(100), _types()
    pub_state, pub_clock = (node.create_publisher(types[t], t, qos) for t in (STATE, CLOCK))
    state = {"k": 0}

    def step() -> None:
        from rosgraph_msgs.msg import Clock
        pub_state.publish(_joint(state["k"], *WIDTH[STATE]))
        clock = Clock()
        clock.clock.sec = state["k"]
        pub_clock.publish(clock)

    def on_u(_msg) -> None:
        state["k"] += 1
        if state["k"] < steps:
            step()

    node.create_subscription(types[U], U, on_u, qos)
    ex = spin_loop(node, SingleThreadedExecutor(context=ctx), "lean")
    try:
        end = time.monotonic() + 60
        while (pub_state.get_subscription_count() < 3 or pub_clock.get_subscription_count() < 1
               or node.count_publishers(U) < 1):
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > end:
                raise RuntimeError("fan-out processes did not match")
        time.sleep(0.5)
        start = time.perf_counter()
        step()
        while state["k"] < steps:
            ex.spin_once(timeout_sec=1.0)
        wall = time.perf_counter() - start
        for p in procs:
            if p.wait(60) != 0:
                raise RuntimeError(f"fan-out process exited {p.returncode}")
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
        ex.close()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return {"steps_per_s": steps / wall}


if __name__ == "__main__":
    role(sys.argv[1], int(sys.argv[2]))
