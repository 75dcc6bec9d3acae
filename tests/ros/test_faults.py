"""Bad input on every input topic, live inspection, realtime mode, node errors."""

from __future__ import annotations

import math
import os
import re
import signal
import time

import numpy as np
import pytest

from gaas_ros.bag.reader import records

from inject import INJECTED, READERS, run_injected
from paths import CONFIG, ROOT
from rosproc import Watch, gaas, unique_domain


@pytest.mark.load
def test_bad_messages_are_rejected_and_the_run_goes_on(tmp_path, processes, ros_domain):
    from sensor_msgs.msg import JointState

    bag = tmp_path / "faults.mcap"
    run = processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--duration", "150",
                     "--record", str(bag), "--foreign-publishers", "accept"], cwd=ROOT)
    bad = []
    for topic in INJECTED:
        for position in ([1.0, 2.0, 3.0, 4.0, 5.0], [math.nan] * (2 if "plant" in topic else 1), [math.inf, 0.0]):
            msg = JointState()
            msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 12345     # off the 0.1 s step grid
            msg.position = position
            bad.append((topic, msg))
    code = run_injected(run, ros_domain, bad)
    assert code == 0, run.output
    diag = [st for rec in records(bag, ["/diagnostics"]) for st in rec.message().status]
    rejected = [st for st in diag if st.level[0] == 2 and "rejected message" in st.message]
    topics_named = {t for t in ("plant/input", "plant/state", "abstract/state", "abstract/input", "abstract/jumps")
                    if any(t in st.message for st in rejected)}
    assert topics_named == {"plant/input", "plant/state", "abstract/state", "abstract/input", "abstract/jumps"}
    # every input the interface published is finite, and the run still completed every step
    msgs = [r.message() for r in records(bag, ["/plant/input"])]
    injected = [m for m in msgs if m.header.stamp.nanosec == 12345]
    ours = [list(m.position) for m in msgs if m.header.stamp.nanosec != 12345]
    assert len(injected) == 3 and len(ours) == 1501
    assert np.all(np.isfinite(ours))
    assert "exit status                      0" in run.output


def test_malformed_bytes_are_rejected_and_the_run_goes_on(processes, ros_domain):
    """Bytes that are not a JointState (cut short, a corrupt count, not CDR), published raw on each loop
    topic: every reader rejects each with an ERROR naming the topic, and the run completes unchanged."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    run = processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--duration", "150",
                     "--foreign-publishers", "accept"], cwd=ROOT)
    msg = JointState()
    msg.header.stamp.sec, msg.name, msg.position = 1, ["x[0]", "x[1]"], [1.0, 2.0]
    whole = serialize_message(msg)
    corrupt = whole[:20] + (2**31).to_bytes(4, "little") + whole[24:]
    bad = [(t, data) for t in INJECTED for data in (whole[:30], corrupt, b"\x07\x07 not CDR")]
    code = run_injected(run, ros_domain, bad)
    assert code == 0, run.output
    # each reader's ERROR, from its log (a /diagnostics reader that matches late would miss best-effort statuses)
    malformed = [line for line in run.output.splitlines()
                 if "[ERROR]" in line and "rejected:" in line and "malformed sensor_msgs/JointState" in line]
    readers = sum(len(READERS[t]) for t, _ in bad)
    assert len(malformed) == readers, "\n".join(malformed)
    assert {t for t in INJECTED if any(t.lstrip("/") in m for m in malformed)} == set(INJECTED)
    assert "exit status                      0" in run.output


def test_topic_echo_once_during_a_run(processes, ros_domain):
    domain = ros_domain
    run = processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--duration", "100000"],
                    expect=130, stop_timeout=30, cwd=ROOT)     # longer than the test: stopped with SIGINT after it
    assert run.wait_for("started:", 90), run.output
    r = gaas(["topic", "echo", "plant/state", "--once", "--wait", "60"], domain, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "header:" in r.stdout and "position:" in r.stdout and "x[0]" in r.stdout
    r = gaas(["topic", "list", "-t"], domain, timeout=60)
    assert "/plant/state [sensor_msgs/msg/JointState]" in r.stdout
    r = gaas(["node", "list"], domain, timeout=60)
    assert {"/interface", "/abstract_planner", "/plant_simulator"} <= set(r.stdout.split())
    r = gaas(["topic", "hz", "/plant/state", "--reports", "1", "--window", "1.5"], domain, timeout=60)
    assert "average rate:" in r.stdout


@pytest.mark.load
def test_realtime_mode_runs_on_wall_clock(tmp_path):
    bag = tmp_path / "rt.mcap"
    r = gaas(["launch", str(CONFIG / "case_study_2.yaml"), "--mode", "realtime", "--duration", "3", "--step", "0.05",
              "--record", str(bag), "--quiet"], unique_domain())
    assert r.returncode == 0, r.stdout + r.stderr
    n = sum(1 for _ in records(bag, ["/plant/state"]))
    assert 55 <= n <= 62                              # 3 s at 20 Hz (+ the initial state)
    assert "real-time factor" in r.stdout
    factor = float(r.stdout.split("real-time factor")[1].split()[0])
    assert factor < 1.2          # paced by the wall clock: never (much) faster than real time


def test_node_without_scenario_fails_clearly():
    r = gaas(["run", "interface"], unique_domain(), timeout=60)
    assert r.returncode == 2 and "parameter scenario: a scenario file is required" in r.stderr
    assert "Traceback" not in r.stderr


def test_parameters_are_read_only(processes, ros_domain):
    import rclpy
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    node_proc = processes(["-m", "gaas_ros.cli", "run", "abstract_planner", "--ros-args", "-p",
                           f"scenario:={CONFIG / 'case_study_1.yaml'}"])       # exits 0 on SIGINT after the test
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    node = rclpy.create_node("param_probe", context=ctx)
    try:
        assert node_proc.wait_for("configured: certificate", 60), node_proc.output
        client = node.create_client(SetParameters, "/abstract_planner/set_parameters")
        assert client.wait_for_service(timeout_sec=20)
        future = client.call_async(SetParameters.Request(parameters=[Parameter("step", value=0.5).to_parameter_msg()]))
        executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        executor.spin_until_future_complete(future, timeout_sec=20)
        result = future.result().results[0]
        assert not result.successful and "read-only" in result.reason
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize("policy", ["hold", "zero"])
@pytest.mark.load
def test_realtime_staleness_is_reported_and_the_safe_input_applied(tmp_path, processes, ros_domain, policy):
    """Planner paused (SIGSTOP) 1.5 s, later the plant: ERROR on /diagnostics naming what is stale; while
    the abstract samples are stale the interface applies the configured safe input, never an extrapolation.
    Each pause starts at a simulated time the plant has reached (t = 1 s, then 4 s of 8), so both fall inside
    the run however slowly it starts; the pauses themselves are wall-clock, as realtime staleness is."""
    bag = tmp_path / "stale.mcap"
    run = processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_2.yaml"), "--mode", "realtime",
                     "--step", "0.01", "--duration", "8", "--stale-timeout", "0.3", "--stale-policy", policy,
                     "--record", str(bag)], cwd=ROOT)
    assert run.wait_for("started:", 90), run.output
    pids = {n: int(p) for n, p in re.findall(r"\[launch\] started (\w+) \(pid (\d+)\)", run.output)}
    with Watch(ros_domain) as watch:
        for victim, at in (("abstract_planner", 1.0), ("plant_simulator", 4.0)):
            assert watch.wait_sim_time(at, 60), (victim, watch.t, run.output)
            os.kill(pids[victim], signal.SIGSTOP)        # a process we started, by PID
            time.sleep(1.5)
            os.kill(pids[victim], signal.SIGCONT)
    code = run.wait(120)
    assert code == 0, run.output
    diag = [st for rec in records(bag, ["/diagnostics"]) for st in rec.message().status]
    stale_abstract = [st for st in diag if st.level[0] == 2 and "abstract samples are stale" in st.message]
    stale_plant = [st for st in diag if st.level[0] == 2 and "plant/state is stale" in st.message]
    assert stale_abstract and stale_plant, [st.message for st in diag if st.level[0]]
    want = "holding the last valid u" if policy == "hold" else "applying u = 0"
    assert all(want in st.message for st in stale_abstract)
    # during the stale window the applied inputs are the safe ones
    stale_t = {float(v.value) for st in stale_abstract for v in st.values if v.key == "t"}
    u = {r.message().header.stamp.sec + r.message().header.stamp.nanosec * 1e-9: np.array(r.message().position)
         for r in records(bag, ["/plant/input"])}
    window = sorted(t for t in u if any(abs(t - s) < 1e-6 for s in stale_t))
    assert len(window) >= 10
    assert all(np.all(np.isfinite(v)) for v in u.values())
    if policy == "zero":
        assert all(np.all(u[t] == 0) for t in window)
    else:                                       # each stale episode holds the input in force before it
        episodes = np.split(np.array(window), np.flatnonzero(np.diff(window) > 0.015) + 1)
        times = sorted(u)
        for ep in episodes:
            before = u[times[times.index(ep[0]) - 1]]
            assert all(np.array_equal(u[t], before) for t in ep), [u[t].tolist() for t in ep]
