"""The run report (gaas_ros/ros/run_report.py): its schema, and that `gaas launch` prints what the reports say."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

from gaas_ros.ros.run_report import RunReport, decode, delivered_counts, encode
from paths import CONFIG, ROOT
from rosproc import Watch, gaas, unique_domain

FULL = RunReport("interface", 0, {"/plant/input": 21, "/diagnostics": 2}, [], 76.5, 78.25, None,
                 relation={"steps": 21, "max_output_error": 0.1, "method": "gaas", "mismatch_first_t": None},
                 governor=None)


def test_a_report_reads_back_exactly():
    for report in (FULL, RunReport("plant_simulator", 1, {}, ["/plant/state"], None, 80.0, 0.079),
                   RunReport("abstract_planner", 0, governor={"governor": "spread", "jump_fraction": 0.7985976709081166})):
        msg = encode(report)
        assert decode(msg) == report
        assert msg.level == (DiagnosticStatus.OK if report.exit_code == 0 else DiagnosticStatus.ERROR)
        assert msg.name == f"gaas_ros: {report.node}"


def test_an_undeclared_key_or_a_value_that_is_not_json_is_refused_naming_it():
    msg = encode(FULL)
    msg.values.append(KeyValue(key="speed", value="1"))
    with pytest.raises(ValueError, match="undeclared key 'speed'"):
        decode(msg)
    msg = encode(FULL)
    msg.values[0].value = "zero"
    with pytest.raises(ValueError, match="exit_code is not JSON"):
        decode(msg)
    with pytest.raises(ValueError, match="no exit_code"):
        decode(DiagnosticStatus(name="gaas_ros: interface"))


def test_counts_are_known_only_once_every_node_delivered_all():
    a = RunReport("a", 0, {"/x": 2, "/diagnostics": 1})
    b = RunReport("b", 0, {"/diagnostics": 3})
    assert delivered_counts({"a": a, "b": b}, ("a", "b")) == {"/x": 2, "/diagnostics": 4}
    assert delivered_counts({"a": a}, ("a", "b")) is None                                  # b never reported
    assert delivered_counts({"a": a, "b": RunReport("b", 0, {}, ["/y"])}, ("a", "b")) is None   # not acknowledged
    assert delivered_counts({"a": a, "b": RunReport("b", 1)}, ("a", "b")) is None           # failed


def test_no_process_reads_another_ones_output():
    """Results leave a process only as its run report: no stdout line protocol, no stdin handshake."""
    pattern = re.compile(r"gaas-(summary|exit|teardown|governor)|stdin=subprocess\.PIPE|counts.from.stdin")
    hits = [f"{p.relative_to(ROOT)}:{i}" for p in (ROOT / "gaas_ros").rglob("*.py")
            for i, line in enumerate(p.read_text().splitlines(), 1) if pattern.search(line)]
    assert hits == []


def test_gaas_launch_prints_what_the_run_reports_say(tmp_path):
    """`gaas launch --json` is built from the reports: the same ones a `ros2 topic echo` of the report topics
    gets (here a reader of its own beside the launcher)."""
    domain = unique_domain()
    bag = tmp_path / "run.mcap"
    with Watch(domain) as watch:
        r = gaas(["launch", str(CONFIG / "case_study_1.yaml"), "--duration", "2", "--record", str(bag), "--json",
                  "--quiet"], domain)
        assert r.returncode == 0, r.stderr
        reports = {n: watch.report(n, 30) for n in ("abstract_planner", "interface", "plant_simulator", "recorder")}
    out = json.loads(r.stdout)
    assert all(reports.values()), reports
    assert out["interface"] == reports["interface"].relation and out["interface"]["steps"] == 21
    assert out["governor"] is not None and out["governor"] == reports["abstract_planner"].governor
    assert out["published"] == {n: rep.counts for n, rep in reports.items()}
    assert out["exit_codes"] == {n: 0 for n in reports} == {n: rep.exit_code for n, rep in reports.items()}
    assert out["wall_time_s"] == reports["plant_simulator"].loop_s and out["wall_time_s"] > 0
    assert out["recorded_published"].endswith("(none lost)"), out["recorded_published"]
    assert sum(reports["recorder"].counts.values()) == sum(reports["interface"].counts.get(t, 0) + sum(
        reports[n].counts.get(t, 0) for n in ("abstract_planner", "plant_simulator")) for t in reports["recorder"].counts)
    assert Path(bag).stat().st_size > 0
