"""Every workaround of an upstream limit lives in gaas_ros/ros/compat/: nothing outside it touches rclpy's
private attributes or its C extension, and each compat module says what it works around and when it can go."""

from __future__ import annotations

import ast
import re

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode
from std_msgs.msg import String
from std_srvs.srv import Trigger

from paths import ROOT
from rosproc import unique_domain

PACKAGE = ROOT / "gaas_ros" / "gaas_ros"
COMPAT = PACKAGE / "ros" / "compat"
PRIVATE_MODULES = ("rclpy.impl", "rclpy._rclpy_pybind11")


def rclpy_private_names() -> set[str]:
    """The private attribute names of rclpy's objects a node works with (instances: what __init__ sets too)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=unique_domain())
    try:
        node = LifecycleNode("compat_probe", context=ctx)
        objects = [node, node.create_publisher(String, "t", 1), node.create_subscription(String, "t", print, 1),
                   node.create_timer(1.0, lambda: None), node.create_client(Trigger, "s"),
                   node.create_service(Trigger, "s", lambda rq, rs: rs), SingleThreadedExecutor(context=ctx), ctx]
        names = {n for o in objects for n in dir(o) if n.startswith("_") and not n.startswith("__")}
        node.destroy_node()
        return names
    finally:
        rclpy.try_shutdown(context=ctx)


def test_nothing_outside_compat_touches_a_private_rclpy_attribute():
    private = rclpy_private_names()
    assert {"_state_machine", "_parameter_overrides", "_service_change_state"} <= private   # the probe sees them
    hits = []
    for path in PACKAGE.rglob("*.py"):
        if COMPAT in path.parents:
            continue
        tree = ast.parse(path.read_text())
        for n in ast.walk(tree):
            if isinstance(n, ast.Attribute) and n.attr in private:
                hits.append(f"{path.relative_to(ROOT)}:{n.lineno}: .{n.attr}")
            if isinstance(n, ast.ImportFrom) and (n.module or "").startswith(PRIVATE_MODULES):
                hits.append(f"{path.relative_to(ROOT)}:{n.lineno}: from {n.module}")
    assert hits == []


def test_each_compat_module_says_what_it_works_around_and_when_it_can_go():
    modules = [p for p in COMPAT.glob("*.py") if p.name != "__init__.py"]
    assert modules
    for path in modules:
        doc = ast.get_docstring(ast.parse(path.read_text())) or ""
        for field in ("Limitation:", "Upstream:", "Remove when:", "Drift test:"):
            assert field in doc, f"{path.name}: its docstring lacks {field!r}"
        test = re.search(r"Drift test:\s*(\S+)", doc)[1]
        assert (ROOT / test.split("::")[0]).exists(), f"{path.name}: drift test {test} does not exist"
