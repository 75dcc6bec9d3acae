"""Only the expected publisher drives the loop (issue 13; ros/provenance.py).

An intruder process publishes well-formed, on-grid plant/input and abstract/input into a live run. With
the default `--foreign-publishers refuse` each node that reads them reports the intruder once (ERROR on
/diagnostics with its node name and GID) and the run equals the offline simulation; the negative
control (`accept`) shows that the same samples do reach the loop otherwise.
"""

from __future__ import annotations

import os
import re
import signal
import time

import numpy as np
import pytest

from gaas_ros.bag.reader import records
from gaas_ros.core.rollout import IntervalBound
from gaas_ros.core.scenario import load_scenario
from gaas_ros.ros.names import node_of

from paths import CONFIG, ROOT
from rosproc import Watch, unique_domain
from reference import offline

SCENARIO = CONFIG / "case_study_1.yaml"
MARK = "intruder"          # frame_id of the intruder's messages: the test tells them apart in the recording


def _intruder(domain: int):
    import rclpy

    from gaas_ros.ros.qos import control_qos
    from sensor_msgs.msg import JointState

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node(MARK, context=ctx)
    pubs = {t: node.create_publisher(JointState, t, control_qos(10, mode)) for t, mode in
            (("/plant/input", "lockstep"), ("/abstract/input", "lockstep"))}
    return ctx, node, pubs


def _messages(t_from: float, step: float, m: int, mr: int) -> list[tuple[str, object]]:
    """Valid-looking samples for the next steps from t_from: u and û well inside their bounds, no jumps."""
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    from gaas_ros.ros.messages import input_message, joint_state, topic_labels

    out = []
    for j in range(6):
        t = t_from + j * step
        u = joint_state(t, np.full(m, 0.05), topic_labels("plant/input", m))
        uh = input_message(t, np.full(mr, 0.02), np.zeros(mr), IntervalBound(0.0, 1.0, 0.02), 0)
        for topic, data in (("/plant/input", u), ("/abstract/input", uh)):
            msg = deserialize_message(data, JointState)           # the nodes' bytes, marked as ours
            msg.header.frame_id = MARK
            out.append((topic, msg))
    return out


def _foreign_reports(statuses) -> dict[str, str]:
    """node → the text of its 'foreign publisher' ERROR."""
    return {st.name.removeprefix("gaas_ros: "): st.message for st in statuses
            if st.level[0] == 2 and "foreign publisher" in st.message}


@pytest.mark.parametrize("policy", ["refuse", "accept"])
def test_an_intruder_in_lockstep_is_refused_and_the_run_equals_offline(tmp_path, processes, ros_domain, policy):
    bag = tmp_path / "run.mcap"
    domain = ros_domain
    sc = load_scenario(SCENARIO)
    problem = sc.resolve().problem
    step, duration = sc.simulation.step, 60.0
    run = processes(["-m", "gaas_ros.cli", "launch", str(SCENARIO), "--duration", f"{duration:g}", "--record",
                     str(bag), "--foreign-publishers", policy], cwd=ROOT)
    ctx, node, pubs = _intruder(domain)
    try:
        with Watch(domain) as watch:
            assert run.wait_for("matched /plant/state", 120), run.output
            pids = {n: int(p) for n, p in re.findall(r"\[launch\] started (\w+) \(pid (\d+)\)", run.output)}
            assert watch.wait_sim_time(10.0, 120), run.output
            for pub, readers in ((pubs["/plant/input"], 2), (pubs["/abstract/input"], 2)):   # a node + the recorder
                assert watch.until(lambda: pub.get_subscription_count() >= readers, 60), run.output
            os.kill(pids["abstract_planner"], signal.SIGSTOP)     # the loop holds still at the step it awaits
            try:
                time.sleep(0.3)
                for topic, msg in _messages(watch.t, step, problem.concrete.m, problem.abstract.m):
                    pubs[topic].publish(msg)
                want = {"plant_simulator", "interface"} if policy == "refuse" else set()
                watch.until(lambda: want <= set(_foreign_reports(watch.statuses)), 10.0 if want else 2.0)
            finally:
                os.kill(pids["abstract_planner"], signal.SIGCONT)
            code = run.wait(300)
            reports = _foreign_reports(watch.statuses)
    finally:
        node.destroy_node()
        import rclpy
        rclpy.try_shutdown(context=ctx)
    out = run.output
    assert code == 0, out
    states = [r.message() for r in records(bag, ["/plant/state"])]
    x = np.array([list(s.position) for s in states])
    off = offline(SCENARIO, step, duration)
    assert len([r for r in records(bag, ["/plant/input"]) if r.message().header.frame_id == MARK]) == 6
    if policy == "accept":            # the negative control: the intruder's u reached the plant
        assert x.shape != off.x.shape or not np.allclose(x, off.x, atol=1e-9, rtol=0), "the intrusion had no effect"
        assert not reports
        return
    np.testing.assert_allclose(x, off.x, atol=1e-9, rtol=0)
    u = np.array([list(r.message().position) for r in records(bag, ["/plant/input"])
                  if r.message().header.frame_id != MARK])
    np.testing.assert_allclose(u, off.u, atol=1e-9, rtol=0)
    v = np.array([r.message().data for r in records(bag, ["/interface/simulation_function"])])
    np.testing.assert_allclose(v, off.V, atol=1e-9)
    gid = node_gid = None
    for who, topic in (("plant_simulator", "plant/input"), ("interface", "abstract/input")):
        text = reports[who]
        assert topic in text and f"node /{MARK}" in text, text
        gid = re.search(r"GID ([0-9a-f.]+)", text)[1]
        node_gid = node_gid or gid
    recorded = [st for r in records(bag, ["/diagnostics"]) for st in r.message().status if "foreign publisher" in st.message]
    assert len(recorded) == 2, [st.message for st in recorded]       # once per reader and intruder publisher
    assert all(kv.value == f"/{MARK}" for st in recorded for kv in st.values if kv.key == "foreign_node")
    assert re.search(r"rejected messages\s+(\d+)", out) and int(re.search(r"rejected messages\s+(\d+)", out)[1]) >= 6


def test_an_intruder_in_realtime_is_refused_and_reported(processes, ros_domain):
    """Realtime alike: the newer-stamped intruder samples are refused and each reader reports it once."""
    domain = ros_domain
    sc = load_scenario(CONFIG / "case_study_2.yaml")
    problem = sc.resolve().problem
    run = processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_2.yaml"), "--mode", "realtime",
                     "--duration", "6", "--step", "0.05"], cwd=ROOT)
    ctx, node, pubs = _intruder(domain)
    try:
        with Watch(domain) as watch:
            assert watch.wait_sim_time(1.0, 120), run.output
            for pub in pubs.values():
                assert watch.until(lambda: pub.get_subscription_count() >= 1, 30), run.output
            for topic, msg in _messages(watch.t + 0.5, 0.05, problem.concrete.m, problem.abstract.m):
                pubs[topic].publish(msg)
            assert watch.until(lambda: {"plant_simulator", "interface"} <= set(_foreign_reports(watch.statuses)), 30), \
                (watch.statuses, run.output)
            code = run.wait(120)
    finally:
        node.destroy_node()
        import rclpy
        rclpy.try_shutdown(context=ctx)
    assert code == 0, run.output
    assert run.output.count("foreign publisher node /intruder") == 2, run.output


def test_the_sample_gid_is_the_graph_gid():
    """The rcl structures ros/provenance.py reads (rmw_message_info_t, rcutils_uint8_array_t): the GID taken
    with a sample equals the publisher's endpoint GID in the graph, and the sample deserializes whole."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    from gaas_ros.ros.provenance import Guard
    from gaas_ros.ros.qos import control_qos

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=unique_domain())
    try:
        a = rclpy.create_node("a", context=ctx)
        b = rclpy.create_node("b", context=ctx)
        got, refused = [], []
        named = [False]           # first the graph names no publisher: samples are held, in order
        sub = a.create_subscription(String, "/t", got.append, control_qos(10))
        guard = Guard(sub, "/b", lambda *r: refused.append(r), lambda: None, lambda topic: {
            bytes(i.endpoint_gid): node_of(i)
            for i in a.get_publishers_info_by_topic(topic)} if named[0] else {})
        ours = b.create_publisher(String, "/t", control_qos(10))
        theirs = a.create_publisher(String, "/t", control_qos(10))      # node /a: not the expected /b
        ex = SingleThreadedExecutor(context=ctx)
        end = time.monotonic() + 30
        while sub.get_publisher_count() < 2 and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        ours.publish(String(data="x" * 1000))                       # longer than the guard's first buffer
        theirs.publish(String(data="foreign"))
        ours.publish(String(data="second"))
        while len(guard.held) < 3 and time.monotonic() < end:
            guard.deliver()
            time.sleep(0.01)
        assert not got and not refused and len(guard.held) == 3
        named[0] = True
        guard.release()
        assert [m.data for m in got] == ["x" * 1000, "second"]
        graph = {node_of(i): bytes(i.endpoint_gid)
                 for i in a.get_publishers_info_by_topic("/t")}
        assert guard.pinned == graph["/b"]
        assert refused == [("/t", "/a", graph["/a"])]
        guard.close()
        ex.shutdown()
    finally:
        rclpy.try_shutdown(context=ctx)
