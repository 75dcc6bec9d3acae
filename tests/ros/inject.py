"""Fault injection into a live run: foreign publishers on every input topic of the loop, and a lockstep run
held still (its planner stopped) while they publish."""

from __future__ import annotations

import os
import re
import signal

from rosproc import Process, Watch


# who reads each input topic: a rejection names the reader (`gaas_ros: <node>`) and the topic
READERS = {"/plant/state": ("interface", "abstract_planner"), "/plant/input": ("plant_simulator",),
           "/abstract/state": ("interface",), "/abstract/input": ("interface",), "/abstract/jumps": ("interface",)}
INJECTED = tuple(READERS)      # every input topic of the loop


def injector(domain):
    import rclpy
    from sensor_msgs.msg import JointState

    from gaas_ros.ros.qos import control_qos

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("fault_injector", context=ctx)
    pubs = {t: node.create_publisher(JointState, t, control_qos(10))
            for t in INJECTED}
    return ctx, node, pubs


def run_injected(run: Process, domain: int, messages: list[tuple[str, object]]) -> int:
    """Once `run` steps, inject `messages` [(topic, JointState or bytes)] with inject_while_held; the run's
    exit code."""
    ctx, node, pubs = injector(domain)
    try:
        assert run.wait_for("started:", 90), run.output
        inject_while_held(run, domain, pubs, messages)
        return run.wait(600)
    finally:
        node.destroy_node()
        import rclpy
        rclpy.try_shutdown(context=ctx)


def rejections(statuses, but: str = "") -> list:
    """The "rejected message" ERRORs among the statuses, except those of the node `but`."""
    return [st for st in statuses if st.level[0] == 2 and "rejected message" in st.message
            and not (but and st.name.startswith(f"gaas_ros: {but}"))]


def inject_while_held(run: Process, domain: int, pubs: dict, messages: list[tuple[str, object]]) -> None:
    """Publish `messages` [(topic, JointState)] into a lockstep run held still: the planner is stopped
    (SIGSTOP, by PID) so the loop cannot end before every injected message has arrived, whatever the
    machine's speed. Each publisher first matches every reader (and the recorder); the planner resumes
    once the other readers have reported their rejections (it reports its own after that), or after 5 s,
    well inside the plant's lockstep step_timeout (10 s)."""
    pids = {n: int(p) for n, p in re.findall(r"\[launch\] started (\w+) \(pid (\d+)\)", run.output)}
    with Watch(domain) as watch:
        for topic, pub in pubs.items():          # the readers of the topic, and the recorder if there is one
            want = len(READERS[topic]) + ("recorder" in pids)
            assert watch.until(lambda: pub.get_subscription_count() >= want, 60), (topic, pub.get_subscription_count())
        assert watch.until(lambda: watch.diagnostics.get_publisher_count() >= 3, 60), "/diagnostics not matched"
        os.kill(pids["abstract_planner"], signal.SIGSTOP)
        try:
            for topic, msg in messages:
                pubs[topic].publish(msg)
            others = sum(len([r for r in READERS[t] if r != "abstract_planner"]) for t, _ in messages)
            watch.until(lambda: len(rejections(watch.statuses, but="abstract_planner")) >= others, 5.0)
        finally:                                 # (a hang guard only: the recording is what the test checks)
            os.kill(pids["abstract_planner"], signal.SIGCONT)
