"""Issue 11 (3): one certificate per run. Three nodes on a `synthesis:` scenario, started at once as three
`ros2 run`s: one synthesis (the shared cache), one certificate_id; an interface refuses a planner on
another certificate and says so on /diagnostics."""

from __future__ import annotations

import re
import time

import yaml

from paths import CONFIG
from probe import Probe
from rosproc import ros2_run, unique_domain

LOOP = ("interface", "abstract_planner", "plant_simulator")


def test_a_synthesis_scenario_is_synthesized_once_for_three_nodes(tmp_path):
    domain = unique_domain()
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache")}          # an empty cache: someone must synthesize
    params = {"scenario": CONFIG / "case_study_1_synthesis.yaml", "duration": 1.0}
    procs = {n: ros2_run(n, params, domain, env=env) for n in LOOP}
    try:
        codes = {n: p.wait(600) for n, p in procs.items()}
    finally:
        for p in procs.values():
            if p.popen.poll() is None:
                p.stop()
    out = {n: p.output for n, p in procs.items()}
    assert codes == {n: 0 for n in LOOP}, out
    synthesized = [n for n in LOOP if "]: synthesizing the certificate of" in out[n]]
    assert len(synthesized) == 1, out
    ids = {n: re.search(r"configured: certificate ([0-9a-f]{16})", out[n])[1] for n in LOOP}
    assert len(set(ids.values())) == 1, ids
    cached = list((tmp_path / "cache" / "gaas_ros" / "certified").glob("*/case_study_1_synthesis.yaml"))
    assert len(cached) == 1 and "synthesis" not in yaml.safe_load(cached[0].read_text())


def test_the_interface_refuses_a_planner_on_another_certificate(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray

    from gaas_ros.ros.qos import control_qos

    other = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    other["budget"]["rbar_max"] = 0.05                 # still certified, but another relation: another id
    path = tmp_path / "other.yaml"
    path.write_text(yaml.safe_dump(other))
    domain = unique_domain()
    probe = Probe(domain)
    diag = probe.collect(DiagnosticArray, "/diagnostics", control_qos(100))
    procs = {"interface": ros2_run("interface", {"scenario": CONFIG / "case_study_1.yaml"}, domain),
             "abstract_planner": ros2_run("abstract_planner", {"scenario": path}, domain),
             "plant_simulator": ros2_run("plant_simulator", {"scenario": CONFIG / "case_study_1.yaml"}, domain)}
    try:
        assert procs["interface"].wait_for("refusing the abstract samples", 120), procs["interface"].output
        ids = {n: probe.parameter(n, "certificate_id") for n in ("interface", "abstract_planner")}
        assert ids["interface"] != ids["abstract_planner"]
        end = time.monotonic() + 30
        mismatch = []
        while not mismatch and time.monotonic() < end:
            mismatch = [st for m in list(diag) for st in m.status
                        if st.level[0] == 2 and "certificate mismatch" in st.message]
            time.sleep(0.1)
        assert mismatch and ids["abstract_planner"] in mismatch[0].message and ids["interface"] in mismatch[0].message
        time.sleep(2.0)
        assert "started:" not in procs["plant_simulator"].output     # no plant/input offered: the loop never ran
    finally:
        probe.close()
        codes = {n: p.stop(timeout=30) for n, p in procs.items()}
    assert codes == {n: 0 for n in procs}, {n: p.output for n, p in procs.items()}


def test_the_plant_refuses_an_interface_on_another_certificate(tmp_path):
    """The interface and the planner agree with each other on another certificate than the plant's: the
    interface offers plant/input, and the plant refuses to start with it (an ERROR naming both ids)."""
    other = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    other["budget"]["rbar_max"] = 0.05
    path = tmp_path / "other.yaml"
    path.write_text(yaml.safe_dump(other))
    domain = unique_domain()
    procs = {"interface": ros2_run("interface", {"scenario": path}, domain),
             "abstract_planner": ros2_run("abstract_planner", {"scenario": path}, domain),
             "plant_simulator": ros2_run("plant_simulator", {"scenario": CONFIG / "case_study_1.yaml"}, domain)}
    try:
        plant = procs["plant_simulator"]
        assert plant.wait_for("not starting with plant/input from another certificate", 120), plant.output
        line = next(x for x in plant.lines if "not starting with plant/input" in x)
        assert "/interface runs certificate" in line, line
        assert "started:" not in plant.output
    finally:
        codes = {n: p.stop(timeout=30) for n, p in procs.items()}
    assert codes == {n: 0 for n in procs}, {n: p.output for n, p in procs.items()}
