"""ROS conventions a ros2cli user relies on (issue 24, item 8): /diagnostics reaches a default subscriber in
every mode; a lockstep recording's log_time is its simulated time."""

from __future__ import annotations

import os

import pytest

from paths import CONFIG
from probe import Probe
from rosproc import gaas, unique_domain


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_a_default_subscriber_receives_diagnostics(mode):
    """`ros2 topic echo /diagnostics` (reliable, volatile, keep-last 10) matches every node's writer and
    receives their statuses; a best-effort writer (realtime before) offers it nothing."""
    from diagnostic_msgs.msg import DiagnosticArray

    domain = unique_domain()
    probe = Probe(domain)
    try:
        got: list[DiagnosticArray] = []
        probe.node.create_subscription(DiagnosticArray, "/diagnostics", got.append, 10)
        r = gaas(["launch", str(CONFIG / "case_study_1.yaml"), "--mode", mode, "--duration", "2", "--quiet"],
                 domain, timeout=300)
        names = {st.name: st.message for m in list(got) for st in m.status}
    finally:
        probe.close()
    assert r.returncode == 0, r.stdout + r.stderr
    assert names.get("gaas_ros: plant_simulator", "").startswith("run complete"), names
    assert names.get("gaas_ros: interface relation", "").startswith("relation holds"), names


def test_a_lockstep_recording_spans_its_simulated_time_on_log_time(tmp_path):
    """log_time is /clock's time at receipt (`ros2 bag record --use-sim-time`): a 5 s run (50 steps, done in a
    fraction of a second of wall time) spans 5 s on it, in non-decreasing order in the file; each /clock's
    log_time is its own time; publish_time stays the writers' wall clock."""
    from mcap.reader import make_reader

    from gaas_ros.bag.reader import records

    bag = tmp_path / "run.mcap"
    r = gaas(["launch", str(CONFIG / "case_study_1.yaml"), "--duration", "5", "--record", str(bag), "--quiet"],
             unique_domain(), timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    with open(bag, "rb") as f:
        in_file = [m.log_time for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    assert in_file == sorted(in_file)
    span = (in_file[-1] - in_file[0]) / 1e9
    assert abs(span - 5.0) <= 0.1 + 1e-9, span                 # to a step (h = 0.1 s)
    clocks = list(records(bag, ["/clock"]))
    assert len(clocks) == 51
    assert all(c.log_time == c.message().clock.sec * 10**9 + c.message().clock.nanosec for c in clocks)
    assert min(rec.publish_time for rec in records(bag)) > 10**18         # the wall clock's epoch, not t = k·h


def test_a_stalled_diagnostics_reader_does_not_hold_a_realtime_run():
    """A reliable /diagnostics reader that stops acknowledging (SIGSTOP once it has matched and received a
    status) while a realtime run goes on: the nodes neither block on it while running (keep-last replaces
    the oldest sample) nor wait for it at exit."""
    import signal

    from rosproc import Process

    domain = unique_domain()
    reader = Process(["-c", READER], domain)
    run = None
    try:
        assert reader.wait_for("subscribed", 120), reader.output
        run = Process(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--mode", "realtime",
                       "--duration", "4"], domain)
        assert reader.wait_for("received", 120), reader.output + run.output
        os.kill(reader.popen.pid, signal.SIGSTOP)
        code = run.wait(300)
    finally:
        if reader.popen.poll() is None:
            os.kill(reader.popen.pid, signal.SIGCONT)
        reader.stop()
        if run is not None and run.popen.poll() is None:
            run.stop()
    assert code == 0, run.output
    assert "run complete" in run.output and "waiting for readers to acknowledge" not in run.output, run.output


READER = """
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
rclpy.init()
node = rclpy.create_node("slow_diagnostics_reader")
node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: print("received", flush=True), 10)
print("subscribed", flush=True)
rclpy.spin(node)
"""
