"""The spin loops: the rclpy internals the lean loop relies on exist; the standard executor with strict
lockstep (lookahead 0) gives the same run as the offline simulation (the defaults are tested in test_lockstep)."""

from __future__ import annotations

import rclpy

from gaas_ros.bag.tools import loaded
from gaas_ros.core.scenario import load_scenario

from paths import CONFIG
from rosproc import gaas, unique_domain
from test_lockstep import assert_equal_trajectories, offline


def test_rclpy_internals_used_by_the_lean_loop_are_there():
    """Fails loudly if an rclpy upgrade changes what ros/lean.py uses."""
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
