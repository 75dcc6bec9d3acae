"""Issue 11 (2): managed (lifecycle) nodes. With autostart:=false a node waits unconfigured; configure loads
and verifies the certificate (a failing one leaves it unconfigured, an ERROR naming the failed checks);
activate runs. The state is what `ros2 lifecycle get /interface` asks (the standard get_state service)."""

from __future__ import annotations

import time

import pytest
import yaml

from paths import CONFIG, ROOT
from probe import Probe
from rosproc import ros2_run, unique_domain

LOOP = ("interface", "abstract_planner", "plant_simulator")
DATA = ROOT / "tests" / "data"


@pytest.mark.load
def test_configure_activate_run_and_no_node_subscribes_to_clock():
    domain = unique_domain()
    params = {"scenario": CONFIG / "case_study_1.yaml", "duration": 3.0, "autostart": "false"}
    procs = {n: ros2_run(n, params, domain) for n in LOOP}
    probe = Probe(domain)
    try:
        assert {n: probe.state(n) for n in LOOP} == {n: "unconfigured" for n in LOOP}
        names = probe.parameter_names("interface")
        assert {"autostart", "scenario", "mode", "duration", "step", "method", "governor"} <= set(names)
        assert "certificate_id" not in names                        # set by configure
        ids = configure_cleanup_configure(probe, procs)
        assert len(set(ids.values())) == 1 and len(ids["interface"]) == 16, ids
        assert not probe.transition("interface", "deactivate")       # only active → inactive exists
        for n in LOOP:
            assert probe.transition(n, "activate"), procs[n].output
        assert probe.state("interface") == "active"
        # the nodes step on plant/state: /clock has the plant as publisher and no subscriber of the loop
        end = time.monotonic() + 60
        while not probe.node.get_publishers_info_by_topic("/clock") and time.monotonic() < end:
            time.sleep(0.05)
        assert [i.node_name for i in probe.node.get_publishers_info_by_topic("/clock")] == ["plant_simulator"]
        assert [i.node_name for i in probe.node.get_subscriptions_info_by_topic("/clock")] == []
        codes = {n: p.wait(240) for n, p in procs.items()}
    finally:
        probe.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    assert codes == {n: 0 for n in LOOP}, {n: p.output for n, p in procs.items()}
    assert "run complete: 30 steps" in procs["plant_simulator"].output


def configure_cleanup_configure(probe: Probe, procs: dict) -> dict[str, str]:
    """configure → cleanup → configure on every node, the state and certificate_id checked after each; the
    certificate ids of the second configure (equal to the first's)."""
    for n in LOOP:
        assert probe.transition(n, "configure"), procs[n].output
    assert {n: probe.state(n) for n in LOOP} == {n: "inactive" for n in LOOP}
    first = {n: probe.parameter(n, "certificate_id") for n in LOOP}
    for n in LOOP:
        assert probe.transition(n, "cleanup"), procs[n].output
    assert {n: probe.state(n) for n in LOOP} == {n: "unconfigured" for n in LOOP}
    assert not [n for n in LOOP if "certificate_id" in probe.parameter_names(n)]
    for n in LOOP:
        assert probe.transition(n, "configure"), procs[n].output
    assert {n: probe.state(n) for n in LOOP} == {n: "inactive" for n in LOOP}
    again = {n: probe.parameter(n, "certificate_id") for n in LOOP}
    assert again == first, (first, again)
    return again


def test_every_transition_and_shutdown_from_each_state():
    """The standard transitions as `ros2 lifecycle set` sends them, on the three nodes of a run: configure,
    cleanup and configure again; activate (the run starts); deactivate, the plant first (the run ends: a
    second activate is refused); cleanup, configure, activate (a new run from t0, nothing of the first one
    rejected); then shutdown from active (the interface), inactive (the planner, deactivated) and
    unconfigured (the plant, deactivated and cleaned up), each process ending 0."""
    from rosproc import Watch

    domain = unique_domain()
    params = {"scenario": CONFIG / "case_study_1.yaml", "duration": 100000.0, "autostart": "false"}
    procs = {n: ros2_run(n, params, domain) for n in LOOP}
    order = ("plant_simulator", "interface", "abstract_planner")      # the plant first: its readers stay
    probe, watch = Probe(domain), Watch(domain)

    def walk(label: str, state: str, nodes=order) -> None:
        for n in nodes:
            assert probe.transition(n, label), (n, label, procs[n].output)
        assert {n: probe.state(n) for n in nodes} == {n: state for n in nodes}, label

    def running() -> int:
        return sum(st.message.startswith("running") for st in list(watch.statuses))

    try:
        configure_cleanup_configure(probe, procs)
        walk("activate", "active", reversed(order))
        assert watch.until(lambda: running() == 1, 120), {n: p.output for n, p in procs.items()}
        assert watch.wait_sim_time(0.5, 120)
        walk("deactivate", "inactive")
        assert not probe.transition("interface", "activate")           # a deactivated run is not resumed
        assert probe.state("interface") == "inactive"
        walk("cleanup", "unconfigured")
        assert not [n for n in LOOP if "certificate_id" in probe.parameter_names(n)]
        watch.t = -1.0                     # the first run's writers are gone: what comes now is the second's
        walk("configure", "inactive")
        ids = {n: probe.parameter(n, "certificate_id") for n in LOOP}
        assert len(set(ids.values())) == 1 and len(ids["interface"]) == 16, ids
        walk("activate", "active", reversed(order))
        assert watch.until(lambda: running() == 2, 120), {n: p.output for n, p in procs.items()}
        assert watch.wait_sim_time(0.5, 120)
        walk("deactivate", "inactive", ("plant_simulator", "abstract_planner"))
        walk("cleanup", "unconfigured", ("plant_simulator",))
        for n in LOOP:
            assert probe.transition(n, "shutdown"), procs[n].output
        codes = {n: p.wait(120) for n, p in procs.items()}
    finally:
        watch.close()
        probe.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    assert codes == {n: 0 for n in LOOP}, {n: p.output for n, p in procs.items()}
    for n, state in (("plant_simulator", "unconfigured"), ("abstract_planner", "inactive"), ("interface", "active")):
        assert f"shutdown from {state}" in procs[n].output, procs[n].output
    everything = "".join(p.output for p in procs.values())
    assert "Traceback" not in everything and "rejected:" not in everything, everything


def test_a_failing_certificate_leaves_the_node_unconfigured(tmp_path):
    bad = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    bad["certificate"]["K"] = [[1.0, 1.0]]                         # A + BK unstable: the Lyapunov LMI fails
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    domain = unique_domain()
    node = ros2_run("interface", {"scenario": path, "autostart": "false"}, domain)
    probe = Probe(domain)
    try:
        assert probe.state("interface") == "unconfigured"
        assert not probe.transition("interface", "configure")
        assert probe.state("interface") == "unconfigured"
        assert node.wait_for("configure failed", 30), node.output
        line = next(line for line in node.lines if "configure failed" in line)
        assert "ERROR" in line and "the certificate fails" in line and "Lyapunov" in line, line
        assert probe.parameter_names("interface") and "certificate_id" not in probe.parameter_names("interface")
    finally:
        probe.close()
        code = node.stop()
    assert code == 0, node.output


def test_autostart_exits_2_on_a_failing_certificate(tmp_path):
    """`gaas run interface` (and ros2 run) alone must not run on a failing certificate."""
    from rosproc import gaas

    bad = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    bad["certificate"]["K"] = [[1.0, 1.0]]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(bad))
    r = gaas(["run", "interface", "--ros-args", "-p", f"scenario:={path}"], unique_domain(), timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "the certificate fails" in r.stderr and "Traceback" not in r.stderr + r.stdout


def test_autostart_exits_2_on_the_measured_margin_in_realtime():
    """A node refuses at configure a governor it cannot run soundly (realtime applies û a sample late)."""
    node = ros2_run("interface", {"scenario": DATA / "fast_plant.yaml", "mode": "realtime"}, unique_domain())
    assert node.wait(120) == 2, node.output
    assert "'measured' needs mode 'lockstep'" in node.output and "Traceback" not in node.output


def test_a_bug_in_configure_or_activate_is_said_with_its_traceback(monkeypatch):
    """rclpy swallows an exception raised in a transition callback (it only moves to on_error); a node says it
    with the traceback, configure fails (autostart: exit 2) and activate ends the node (exit 1)."""
    import rclpy
    from rclpy.lifecycle import TransitionCallbackReturn

    from gaas_ros.ros import interface_node

    logged: list[str] = []
    rclpy.init(args=["node", "--ros-args", "-p", f"scenario:={CONFIG / 'case_study_1.yaml'}"],
               domain_id=unique_domain())
    try:
        node = interface_node.Interface()
        monkeypatch.setattr(node.get_logger(), "error", logged.append)
        monkeypatch.setattr(interface_node, "RelationMonitor", lambda *a, **k: 1 / 0)
        assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert "ZeroDivisionError" in node.configured_error and "Traceback" in logged[-1], logged
        monkeypatch.undo()
        monkeypatch.setattr(node.get_logger(), "error", logged.append)
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS      # configure again: it works
        monkeypatch.setattr(node, "activate", lambda: [][0])
        assert node.trigger_activate() == TransitionCallbackReturn.FAILURE
        assert "IndexError" in logged[-1] and node.finished and node.exit_code == 1, logged
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
