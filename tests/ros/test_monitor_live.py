"""The monitor live: the interface node and `gaas simulate` count the same (core/monitor.py), bursts between
samples are flagged through abstract/input's interval sups, --fail-on-violation, realtime jumps before the first
plant/state, and `gaas bag plot`/`info` on the new abstract/input layout."""

from __future__ import annotations

import time

import numpy as np
import pytest

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import info_text, loaded
from gaas_ros.core.scenario import load_scenario

from paths import ROOT
from inject import injector as _injector
from reference import assert_equal_trajectories, assert_same_counts, launch, offline
from rosproc import Process, Watch, gaas, unique_domain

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


STEP_COMMANDS = ROOT / "gaas_ros" / "config" / "step_commands.yaml"


def realtime_interface_judges(jumps, expect, *params):
    """A realtime interface on step_commands (margin apriori: its measured margin needs lockstep) that gets the
    jumps on abstract/jumps (stamp 0.1) before any plant/state; its output once `expect` is seen, and the
    relation summary of its run report."""
    from gaas_ros.ros.messages import jumps_message

    import threading

    from rclpy.executors import SingleThreadedExecutor

    from gaas_ros.core.certified import certify

    domain = unique_domain()
    watch = Watch(domain)
    args = [x for p in ("mode:=realtime", "governor_margin:=apriori", "foreign_publishers:=accept", *params)
            for x in ("-p", p)]
    node = Process(["-m", "gaas_ros.cli", "run", "interface", "--ros-args", "-p", f"scenario:={STEP_COMMANDS}",
                    *args], domain, cwd=ROOT)
    ctx, inj, pubs = _injector(domain)
    # the injector poses as the planner: the interface takes abstract samples only from a publisher on its
    # certificate (asked through the publisher's certificate_id parameter, so the injector must answer)
    inj.declare_parameter("certificate_id", certify(STEP_COMMANDS).id)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(inj)
    spinning = threading.Thread(target=executor.spin, daemon=True)
    spinning.start()
    try:
        assert node.wait_for("abstract inputs matched", 90), node.output
        msg: bytes = jumps_message(0.1, jumps)
        end = time.monotonic() + 30
        while pubs["/abstract/jumps"].get_subscription_count() < 1 and time.monotonic() < end:
            time.sleep(0.05)
        pubs["/abstract/jumps"].publish(msg)
        assert node.wait_for(expect, 30), node.output          # the interface judged it
    finally:
        code = node.stop()
        report = watch.report("interface", 30)
        watch.close()
        executor.shutdown()
        inj.destroy_node()
        import rclpy
        rclpy.try_shutdown(context=ctx)
    assert code == 0, node.output
    assert report is not None, node.output
    return node.output, report.relation


def test_realtime_checks_jumps_that_come_before_the_first_plant_state():
    """A jump on abstract/jumps before any plant/state: checked a-priori (ω from the scenario's V_g(t0)) and
    counted, not dropped."""
    _, s = realtime_interface_judges([(0.05, np.zeros(1), np.array([-2.0]), np.array([40.1]))], "violates Cor. 4.3")
    assert s["jumps"] == 1 and s["jumps_failed"] == 1 and s["steps"] == 0, s


def test_live_jumps_are_judged_at_the_runs_jump_fraction():
    """u is held over each step live, so the interface judges a jump against the fraction its step is certified
    for (core/governor.jump_fraction, `auto`: the largest at h = 0.1), not the Corollary's f = 1: a jump at 0.99
    × ε − ω(τ⁻) fails, naming the fraction; with governor_fraction:=1 the same jump passes."""
    from gaas_ros.core import certificate as cf
    from gaas_ros.core.certified import certify
    from gaas_ros.core.governor import GovernorOptions, jump_fraction
    from gaas_ros.core.jumps import JumpMonitor

    c, sc = certify(STEP_COMMANDS), load_scenario(STEP_COMMANDS)
    v0 = cf.simulation_function(c.cert, *sc.initial_state())
    eps, tau = c.problem.epsilon, 0.05
    f = jump_fraction(c.relation, 0.1, GovernorOptions("spread", "apriori"), v0)[0]
    assert 0 < f < 0.9
    size = 0.99 * (eps - JumpMonitor(c.cert, eps, c.rbar_max, sc.initial.t0, v0).omega(tau))
    u1 = np.array([-size / cf.rbar3(c.cert)])
    # the jump at 0.99 of its allowance, then one far beyond any (it fails either way: the run's end marker)
    jumps = [(tau, np.zeros(1), u1, np.array([40.1])), (0.06, u1, u1 - 2.0, np.array([40.1]))]
    out, s = realtime_interface_judges(jumps, "jump at τ = 0.06 violates")
    assert s["jumps"] == 2 and s["jumps_failed"] == 2 and s["jump_fraction"] == pytest.approx(f), s
    assert f"jump at τ = 0.05 violates Cor. 4.3 at jump fraction f = {f:.6g}" in out
    assert "0.99 of the Corollary's allowance" in out and "docs/sampled_data.md" in out
    out, s = realtime_interface_judges(jumps, "jump at τ = 0.06 violates", "governor_fraction:=1.0")
    assert s["jumps"] == 2 and s["jumps_failed"] == 1 and s["jump_fraction"] == 1.0, s
    assert "jump at τ = 0.05" not in out and "jumps judged at jump fraction f = 1 " in out
