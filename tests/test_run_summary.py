"""`gaas launch`'s summary as a pure function of run reports (gaas_ros/run_summary.py): no process started."""

from __future__ import annotations

from gaas_ros.ros.run_report import RunReport
from gaas_ros.run_summary import RunResult, data, loss_report, text, verdict

RELATION = {"method": "gaas", "epsilon": 0.5, "input_bound": 0.569, "statuses": 2, "steps": 21, "jumps": 1,
            "jumps_failed": 0, "jumps_measured_failed": 0, "rbar_violations": 0, "saturated": 0,
            "undeclared_jumps": 0, "max_V": 0.19, "max_output_error": 0.1, "min_margin": 0.31, "rejected": 0}


def result(recorded: dict[str, int], code: dict[str, int | None] | None = None, **reports: RunReport) -> RunResult:
    base = {"abstract_planner": RunReport("abstract_planner", 0, {"/abstract/state": 21, "/diagnostics": 1}),
            "interface": RunReport("interface", 0, {"/plant/input": 21, "/diagnostics": 2}, relation=RELATION),
            "plant_simulator": RunReport("plant_simulator", 0, {"/plant/state": 21}, [], 70.0, 71.0, 0.5),
            "recorder": RunReport("recorder", 0, recorded, [], 60.0, 61.0)}
    base.update(reports)
    codes = {n: 0 for n in base} | (code or {})
    return RunResult("gaas", "lockstep", 0, 0.5, 2.0, {n: r for n, r in base.items() if r is not None}, codes,
                     record="run.mcap", namespace="ns")


ALL = {"/abstract/state": 21, "/diagnostics": 3, "/plant/input": 21, "/plant/state": 21}


def test_every_message_recorded_is_none_lost():
    assert loss_report(result(ALL)) == "66 / 66 on 4 topics (none lost)"


def test_a_short_topic_is_named_with_what_it_lacks():
    assert loss_report(result(ALL | {"/plant/input": 19})) == "64 / 66 on 4 topics (LOST 2 on /plant/input)"


def test_a_process_that_died_leaves_its_topics_unchecked_and_says_so():
    out = loss_report(result(ALL, {"interface": -9}, interface=None))
    assert out.startswith("42 / 42 on 2 topics (none lost); not checked: /diagnostics, ")   # the interface publishes it too
    assert "/ns/interface/model_mismatch" in out and "(interface did not exit cleanly)" in out


def test_more_recorded_than_published_names_another_publisher():
    assert "recorded more than the run's nodes published: 5 on /plant/state" in loss_report(
        result(ALL | {"/plant/state": 26}))


def test_no_recorder_report_and_no_interface_report():
    r = result(ALL, {"recorder": -9}, recorder=None, interface=None)
    assert loss_report(r) == "no recorder count (the recorder did not finish)"
    assert verdict(r) == "the interface reported no summary"
    assert data(r)["interface"] is None and "max ‖y − ŷ‖" not in text(r)


def test_the_table_and_the_json_say_the_same_run():
    r = result(ALL)
    out, js = text(r), data(r)
    assert "max ‖y − ŷ‖                      0.1 against ε = 0.5 (within ε)" in out
    assert "memory (RSS MiB, ready → end)    plant_simulator 70 → 71, recorder 60 → 61" in out
    assert js["interface"] == RELATION and js["real_time_factor"] == 4.0 and js["governor"] is None
    assert js["recorded_published"] == loss_report(r) and verdict(r) == ""
