"""The monitor live: the interface node and `gaas simulate` count the same (core/monitor.py), bursts between
samples are flagged through abstract/input's interval sups, --fail-on-violation, realtime jumps before the first
plant/state, and `gaas bag plot`/`info` on the new abstract/input layout."""

from __future__ import annotations

import json
import time

import numpy as np

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import info_text, loaded
from gaas_ros.core.scenario import load_scenario

from paths import ROOT
from rosproc import Process, gaas, unique_domain
from test_faults import _injector
from test_lockstep import assert_equal_trajectories, assert_same_counts, launch, offline

DATA = ROOT / "tests" / "data"


def test_ramp_and_jumps_live_counts_as_offline_and_fails_on_violation(tmp_path):
    """6 jumps, 3 failed, 501 steps with r̄ > r̄max, no undeclared jump: the same live (lockstep) and offline
    (the interface saturates at b, so offline does too); --fail-on-violation makes it exit 1."""
    path = DATA / "ramp_and_jumps.yaml"
    r, bag = launch(tmp_path, path, "--fail-on-violation")
    assert r.returncode == 1, r.stdout + r.stderr
    assert "--fail-on-violation: ε = 0.5 exceeded" in r.stderr and "3 jumps failed Cor. 4.3" in r.stderr
    assert "r̄ > r̄max at 501 steps" in r.stderr
    sc = load_scenario(path)
    off = offline(path, sc.simulation.step, sc.simulation.duration, saturate=True)
    assert off.monitor["jumps"] == 6 and off.monitor["jumps_failed"] == 3 and off.monitor["rbar_violations"] == 501
    assert_same_counts(r.stdout, off)
    rec = loaded(str(bag))
    assert_equal_trajectories(rec, off)
    # abstract/jumps only for the 6 steps with jumps; every abstract/input says how many its step has
    counts = [m.message().position[-1] for m in records(bag, ["/abstract/input"])]
    assert len(list(records(bag, ["/abstract/jumps"]))) == 6 == sum(counts)


def test_a_burst_between_samples_is_flagged_live(tmp_path):
    path = DATA / "bursts_4_5x.yaml"
    r, bag = launch(tmp_path, path)
    assert r.returncode == 0, r.stdout + r.stderr
    off = offline(path, 0.1, 4.0)
    assert off.monitor["rbar_violations"] == 40
    assert_same_counts(r.stdout, off)
    errors = [st.message for m in records(bag, ["/diagnostics"]) for st in m.message().status if st.level[0] == 2]
    assert sum("over the interval (Thm 4.2 (i))" in e for e in errors) == 40
    # the recording still reads: info, plot (V_g paired by stamp)
    assert "/abstract/input | Type: sensor_msgs/msg/JointState" in info_text(str(bag))
    p = gaas(["bag", "plot", str(bag), "-o", str(tmp_path / "plots")], unique_domain())
    assert p.returncode == 0 and "wrote" in p.stdout, p.stdout + p.stderr
    np.testing.assert_allclose(loaded(str(bag))["V"], off.V, atol=1e-9)


def test_realtime_checks_jumps_that_come_before_the_first_plant_state():
    """A jump on abstract/jumps before any plant/state: checked a-priori (ω from the scenario's V_g(t0)) and
    counted, not dropped."""
    from gaas_ros.ros.messages import jumps_message

    import threading

    from rclpy.executors import SingleThreadedExecutor

    from gaas_ros.core.certified import certify

    domain = unique_domain()
    scenario = ROOT / "gaas_ros" / "config" / "step_commands.yaml"
    node = Process(["-m", "gaas_ros.cli", "run", "interface", "--ros-args", "-p", f"scenario:={scenario}",
                    "-p", "mode:=realtime", "-p", "governor_margin:=apriori", "-p", "foreign_publishers:=accept"],
                   domain, cwd=ROOT)       # the scenario's measured margin needs lockstep
    ctx, inj, pubs = _injector(domain)
    # the injector poses as the planner: the interface takes abstract samples only from a publisher on its
    # certificate (asked through the publisher's certificate_id parameter, so the injector must answer)
    inj.declare_parameter("certificate_id", certify(scenario).id)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(inj)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    try:
        assert node.wait_for("abstract inputs matched", 90), node.output
        msg: bytes = jumps_message(0.1, [(0.05, np.zeros(1), np.array([-2.0]), np.array([40.1]))])
        end = time.monotonic() + 30
        while pubs["/abstract/jumps"].get_subscription_count() < 1 and time.monotonic() < end:
            time.sleep(0.05)
        pubs["/abstract/jumps"].publish(msg)
        assert node.wait_for("violates Cor. 4.3", 30), node.output          # the interface judged it
    finally:
        code = node.stop()
        executor.shutdown()
        inj.destroy_node()
        import rclpy
        rclpy.try_shutdown(context=ctx)
    assert code == 0, node.output
    line = next(x for x in node.lines if x.startswith("gaas-summary "))
    s = json.loads(line.split(" ", 1)[1])
    assert s["jumps"] == 1 and s["jumps_failed"] == 1 and s["steps"] == 0, s
