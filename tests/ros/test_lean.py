"""The spin loops: the rclpy internals the lean loop relies on exist; the standard executor with strict
lockstep (lookahead 0) gives the same run as the offline simulation (the defaults are tested in test_lockstep)."""

from __future__ import annotations

import time

import rclpy

from gaas_ros.bag.tools import loaded
from gaas_ros.core.scenario import load_scenario

from paths import CONFIG
from rosproc import gaas, unique_domain
from reference import assert_equal_trajectories, offline


def test_rclpy_internals_used_by_the_lean_loop_are_there():
    """Fails loudly if an rclpy upgrade changes what ros/compat/lean.py uses."""
    from rclpy.impl.implementation_singleton import rclpy_implementation as impl
    from rclpy.subscription import Subscription
    from sensor_msgs.msg import JointState

    for name in ("clear_entities", "add_subscription", "add_timer", "wait", "get_ready_entities",
                 "destroy_when_not_in_use"):
        assert hasattr(impl.WaitSet, name), name
    assert hasattr(Subscription.CallbackType, "MessageOnly")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=unique_domain())
    try:
        node = rclpy.create_node("lean_probe", context=ctx)
        sub = node.create_subscription(JointState, "/probe", lambda m: None, 10)
        tmr = node.create_timer(1.0, lambda: None)
        for attr in ("take_message", "pointer"):
            assert hasattr(sub.handle, attr), attr
        for attr in ("call_timer", "is_timer_ready", "pointer"):
            assert hasattr(tmr.handle, attr), attr
        assert hasattr(sub, "_callback_type") and hasattr(ctx, "handle")
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def test_standard_executor_strict_lockstep_equals_offline(tmp_path):
    """The fallbacks (rclpy's executor, lookahead 0) give the same run as the defaults and the offline sim."""
    path = CONFIG / "case_study_2.yaml"
    sc = load_scenario(path)
    bag = tmp_path / "standard.mcap"
    r = gaas(["launch", str(path), "--executor", "standard", "--lookahead", "0", "--record", str(bag), "--quiet"],
             unique_domain())
    assert r.returncode == 0, r.stdout + r.stderr
    assert_equal_trajectories(loaded(str(bag)), offline(path, sc.simulation.step, sc.simulation.duration))


def test_lean_loop_takes_one_sample_per_wake_or_all_when_draining():
    """The nodes take one sample per ready subscription per wake (a step's messages in order); the recorder's
    loop (drain) takes every waiting sample at once. Also: while messages stream in, rclpy's executor runs
    less often (STREAMING_SERVICE_PERIOD), else every SERVICE_PERIOD."""
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState

    from gaas_ros.ros.compat import lean
    from gaas_ros.ros.qos import control_qos

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=unique_domain())
    try:
        node = rclpy.create_node("lean_drain", context=ctx)
        got: dict[bool, list[int]] = {False: [], True: []}
        for drain in (False, True):
            pub = node.create_publisher(JointState, f"/drain_{drain}", control_qos(100))
            sub = node.create_subscription(JointState, f"/drain_{drain}", lambda m, d=drain: got[d].append(
                m.header.stamp.sec), control_qos(100))
            loop = lean.LeanLoop(node, SingleThreadedExecutor(context=ctx), drain)
            for k in range(5):
                msg = JointState()
                msg.header.stamp.sec = k
                pub.publish(msg)
            for _ in range(200):                       # until the first sample is there (DDS delivers at once)
                loop.spin_once(timeout_sec=0.05)
                if got[drain]:
                    break
            assert got[drain] == ([0] if not drain else [0, 1, 2, 3, 4]), got
            assert loop.streaming
            node.destroy_subscription(sub)
            node.destroy_publisher(pub)
            loop.close()
        loop.next_service = 0.0
        before = time.monotonic()
        loop.spin_once(timeout_sec=0)                  # streamed: the next pass STREAMING_SERVICE_PERIOD away
        assert loop.next_service - before >= lean.STREAMING_SERVICE_PERIOD - 1e-3
        loop.next_service = 0.0
        before = time.monotonic()
        loop.spin_once(timeout_sec=0)                  # nothing since: SERVICE_PERIOD
        assert loop.next_service - before < lean.STREAMING_SERVICE_PERIOD / 2
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
