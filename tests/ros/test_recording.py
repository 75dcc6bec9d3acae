"""Recordings: independent readers, no lost step, bag play timing, SIGINT mid-run."""

from __future__ import annotations

import re
import time
from collections import Counter
from pathlib import Path

import pytest

from paths import CONFIG, ROOT
from reference import jump_steps
from rosproc import Process, Watch, gaas, pid_alive, unique_domain

TOPICS = {"/abstract/state": "sensor_msgs/msg/JointState", "/abstract/input": "sensor_msgs/msg/JointState",
          "/abstract/jumps": "sensor_msgs/msg/JointState", "/plant/state": "sensor_msgs/msg/JointState",
          "/plant/input": "sensor_msgs/msg/JointState", "/interface/simulation_function": "std_msgs/msg/Float64",
          "/interface/output_error": "std_msgs/msg/Float64", "/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
          "/clock": "rosgraph_msgs/msg/Clock", "/interface/model_mismatch": "std_msgs/msg/Float64"}
JUMPS = "/abstract/jumps"      # published only for a step with jumps (docs/monitor.md)
MISMATCH = "/interface/model_mismatch"   # only with a declared disturbance (docs/robustness.md): empty here


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    bag = tmp_path_factory.mktemp("rec") / "cs1.mcap"
    r = gaas(["launch", str(CONFIG / "case_study_1.yaml"), "--duration", "20", "--record", str(bag), "--quiet"],
             unique_domain())
    assert r.returncode == 0, r.stdout + r.stderr
    statuses = int(re.search(r"diagnostics published\s+(\d+)", r.stdout).group(1))
    assert 2 <= statuses <= 201                  # first and last step at least, at most one per step
    return bag, 201, statuses + 2, jump_steps(20.0)   # 20 s at h = 0.1: steps 0..200; + the plant's "running" and final statuses


def test_mcap_ros2_support_reads_every_topic(recording):
    from mcap_ros2.reader import read_ros2_messages

    bag, n, diagnostics, jumps = recording
    counts, types = Counter(), {}
    for m in read_ros2_messages(str(bag)):
        counts[m.channel.topic] += 1
        types[m.channel.topic] = m.schema.name
    assert types == {t: v for t, v in TOPICS.items() if (t != JUMPS or jumps) and t != MISMATCH}   # (of messages)
    for topic in TOPICS:
        want = {"/diagnostics": diagnostics, JUMPS: jumps, MISMATCH: 0}.get(topic, n)
        assert counts[topic] == want, topic


def test_rosbags_reads_and_deserializes_everything(recording):
    from rosbags.highlevel import AnyReader

    bag, n, diagnostics, jumps = recording
    with AnyReader([Path(bag)]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in conns.items()} == TOPICS
        total = 0
        for conn, _, raw in reader.messages():
            assert reader.deserialize(raw, conn.msgtype) is not None
            total += 1
        assert total == n * (len(TOPICS) - 3) + jumps + diagnostics
        assert "offered_qos_profiles" in conns["/plant/state"].ext.offered_qos_profiles or \
            conns["/plant/state"].ext.offered_qos_profiles is not None


def test_mcap_structure_is_rosbag2_like(recording):
    from mcap.reader import make_reader

    bag, n, diagnostics, jumps = recording
    with open(bag, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        s = reader.get_summary()
    assert header.profile == "ros2"
    assert s.statistics.message_count == n * (len(TOPICS) - 3) + jumps + diagnostics
    assert all(ch.message_encoding == "cdr" and "offered_qos_profiles" in ch.metadata for ch in s.channels.values())
    assert all(sc.encoding == "ros2msg" for sc in s.schemas.values())
    js = next(sc for sc in s.schemas.values() if sc.name == "sensor_msgs/msg/JointState").data.decode()
    assert "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n" in js and "\nMSG: builtin_interfaces/Time\n" in js
    assert s.chunk_indexes and all(ci.compression == "zstd" for ci in s.chunk_indexes)
    assert all(ci.message_index_offsets for ci in s.chunk_indexes)


def test_bag_info_and_export(recording, tmp_path):
    bag, n, _, _ = recording
    r = gaas(["bag", "info", str(bag)], unique_domain())
    assert r.returncode == 0
    assert f"Topic: /plant/state | Type: sensor_msgs/msg/JointState | Count: {n}" in r.stdout
    r = gaas(["bag", "export", str(bag), "--csv", str(tmp_path)], unique_domain())
    assert r.returncode == 0
    rows = (tmp_path / "plant__state.csv").read_text().splitlines()
    assert len(rows) == n + 1 and "position[0]" in rows[0]


def test_bag_plot_writes_the_figure(recording, tmp_path):
    bag, _, _, _ = recording
    r = gaas(["bag", "plot", str(bag), "-o", str(tmp_path)], unique_domain())
    assert r.returncode == 0, r.stderr
    png = tmp_path / "case_study_1_gaas_recorded.png"
    assert png.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.load
def test_bag_play_recreates_topics_with_recorded_timing(recording):
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from gaas_ros.bag.reader import records

    bag, n, _, _ = recording
    recorded = list(records(bag, ["/plant/state"]))
    logged = [r.log_time for r in recorded]
    recorded_span = (logged[-1] - logged[0]) / 1e9
    domain = unique_domain()
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("timing_probe", context=ctx)
    arrivals = []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    # the writer's source timestamp: when the player published, whatever this process's executor lags
    node.create_subscription(JointState, "/plant/state", lambda m, info: arrivals.append((info["source_timestamp"], m)),
                             qos)
    executor = rclpy.executors.SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    play = Process(["-m", "gaas_ros.cli", "bag", "play", str(bag), "--topics", "/plant/state", "--delay", "0.5",
                    "--wait-subscribers", "1"], domain)
    try:
        end = time.monotonic() + 60
        while play.popen.poll() is None and time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(20):
            executor.spin_once(timeout_sec=0.05)
    finally:
        play.stop()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert play.popen.returncode == 0, play.output
    assert len(arrivals) == n
    # The player publishes each message at its start + the recorded offset: never early, whatever the
    # machine's speed; late only by what the machine lags, so the upper bound is a guard against a gross
    # slow-down (say a rate applied twice), not a timing claim.
    played = [(a[0] - arrivals[0][0]) / 1e9 for a in arrivals]
    offsets = [(t - logged[0]) / 1e9 for t in logged]
    print(f"recorded span {recorded_span:.3f} s, played span {played[-1]:.3f} s")
    early = [(k, p, o) for k, (p, o) in enumerate(zip(played, offsets)) if p < o - 0.002]
    assert not early, early[:5]
    assert played[-1] <= 2 * recorded_span + 1.0
    assert [list(a[1].position) for a in arrivals] == [list(r.message().position) for r in recorded]


@pytest.mark.load
def test_sigint_mid_run_leaves_a_valid_mcap_and_no_process(tmp_path, processes, ros_domain):
    from gaas_ros.bag.reader import records, summary

    bag = tmp_path / "cut.mcap"
    run = processes(["-m", "gaas_ros.cli", "launch", str(CONFIG / "case_study_1.yaml"), "--record", str(bag)],
                    expect=130, stop_timeout=30, cwd=ROOT)
    assert run.wait_for("started:", 90), run.output
    with Watch(ros_domain) as watch:             # mid-run: 50 of the 12 001 steps taken
        assert watch.wait_sim_time(5.0, 120), run.output
    code = run.stop(timeout=30)
    assert code == 130, run.output
    pids = [int(p) for p in re.findall(r"\[launch\] started \w+ \(pid (\d+)\)", run.output)]
    assert len(pids) == 4
    # stopped in stages (plant, then planner and interface, recorder last): nothing published is lost
    # (abstract/jumps has messages only once a step has jumps: 8 or 9 topics)
    assert re.search(r"recorded / published\s+(\d+) / \1 on [89] topics \(none lost\)", run.output), run.output
    time.sleep(0.5)
    assert not [p for p in pids if pid_alive(p)]
    s = summary(bag)                         # finalized: summary and statistics present
    counts = Counter(r.topic for r in records(bag))
    assert s.statistics.message_count == sum(counts.values())
    steps = counts["/plant/state"]
    assert 10 < steps < 12001
    # every topic is a gap-free prefix of the run, up to the last messages in flight at the signal (the
    # planner runs one step ahead; a sender that exits on SIGINT takes its unacknowledged samples along)
    for topic in ("/plant/state", "/abstract/state", "/abstract/input", "/plant/input"):
        stamps = [r.message().header.stamp for r in records(bag, [topic])]
        k = [round((st.sec + st.nanosec * 1e-9) / 0.1) for st in stamps]
        assert k == list(range(len(k))), topic
        assert abs(len(k) - steps) <= 3, topic
    assert abs(counts["/interface/simulation_function"] - steps) <= 3
