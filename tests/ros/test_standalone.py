"""Issue 11 (1): the three nodes stand on their own, as `ros2 run gaas_ros NODE --ros-args -p scenario:=FILE`
starts them in three terminals: in any order, no use_sim_time, each exits 0 by itself when the run completes."""

from __future__ import annotations

import random
import time

import pytest

from paths import CONFIG
from rosproc import Watch, ros2_run, unique_domain

LOOP = ("plant_simulator", "interface", "abstract_planner")
SEED = 20261215


def run_three(params: dict[str, object], order: tuple[str, ...], gaps: list[float]):
    domain = unique_domain()
    procs = {}
    watch = Watch(domain)
    try:
        for name, gap in zip(order, gaps):
            procs[name] = ros2_run(name, params, domain)
            time.sleep(gap)                     # the next terminal is opened a little later
        codes = {name: p.wait(240) for name, p in procs.items()}      # hang guard only: they end by themselves
        reports = {name: watch.report(name, 30) for name in procs}
    finally:
        watch.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    return codes, procs, reports


@pytest.mark.parametrize("case", range(3))
def test_lockstep_in_any_order_each_node_exits_0_by_itself(case):
    rng = random.Random(SEED + case)
    order = tuple(rng.sample(LOOP, 3))
    gaps = [rng.choice([0.0, 0.3, 2.0]) for _ in order]
    print(f"seed {SEED + case}: order {order}, gaps {gaps}")
    codes, procs, reports = run_three({"scenario": CONFIG / "case_study_1.yaml", "duration": 2}, order, gaps)   # `:=2`, an integer
    out = {n: p.output for n, p in procs.items()}
    assert codes == {n: 0 for n in LOOP}, out
    s = reports["interface"].relation
    assert s["steps"] == 21 and s["rejected"] == 0, out["interface"]      # t0 … t20, nothing lost or refused
    assert "run complete: 20 steps" in out["plant_simulator"]
    for name in LOOP:
        assert "use_sim_time" not in out[name]
        assert reports[name].exit_code == 0, out[name]        # it reached its run report: not killed


def test_realtime_with_a_duration_ends_by_itself():
    codes, procs, reports = run_three({"scenario": CONFIG / "case_study_2.yaml", "mode": "realtime", "duration": 1.5,
                              "step": 0.05}, ("interface", "plant_simulator", "abstract_planner"), [0.5, 0.5, 0.0])
    assert codes == {n: 0 for n in LOOP}, {n: p.output for n, p in procs.items()}
    assert "run complete: 30 steps" in procs["plant_simulator"].output
    assert reports["interface"].relation["steps"] >= 20      # best-effort: the first samples may precede û


def test_explicit_use_sim_time_is_honoured():
    """A user who still sets use_sim_time gets it (the node's parameter says so); the run is unaffected, since
    the planner and the interface step on plant/state and their timers run on the steady clock."""
    domain = unique_domain()
    procs = {n: ros2_run(n, {"scenario": CONFIG / "case_study_1.yaml", "duration": 1.0,
                             **({"use_sim_time": "true"} if n != "plant_simulator" else {})}, domain) for n in LOOP}
    watch = Watch(domain)
    try:
        codes = {n: p.wait(240) for n, p in procs.items()}
        reports = {"interface": watch.report("interface", 30)}
    finally:
        watch.close()
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    assert codes == {n: 0 for n in LOOP}, {n: p.output for n, p in procs.items()}
    assert reports["interface"].relation["steps"] == 11
    # the parameter is what the user set (and false by default): asked of a node waiting unconfigured
    from probe import Probe

    domain = unique_domain()
    nodes = {name: ros2_run("interface", {"scenario": CONFIG / "case_study_1.yaml", "autostart": "false",
                                          **extra}, domain, args=["--ros-args", "-r", f"__node:={name}"])
             for name, extra in (("set", {"use_sim_time": "true"}), ("unset", {}))}
    probe = Probe(domain)
    try:
        values = {name: probe.parameter(name, "use_sim_time") for name in nodes}
    finally:
        probe.close()
        for node in nodes.values():
            node.stop()
    assert values == {"set": True, "unset": False}, {n: p.output for n, p in nodes.items()}
