"""The `gaas` command as a user runs it: exit codes, JSON, plots, errors without tracebacks."""

import json
import os
import subprocess
import sys

import pytest
import yaml

from paths import CONFIG, ROOT


def gaas(*args: str, cwd=ROOT) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"))
    return subprocess.run([sys.executable, "-m", "gaas_ros.cli", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=600)


def test_verify_case_study_1_json():
    r = gaas("verify", str(CONFIG / "case_study_1.yaml"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    v = out["verification"]
    assert v["passed"] is True
    b = v["bounds"]
    assert round(b["rbar3"], 4) == 2.0558 and round(b["rate_bound"], 4) == 0.0486
    assert round(b["rate_bound_full_budget"], 4) == 0.0608 and round(b["input_bound_paper"], 4) == 0.5690
    names = {c["name"] for c in v["checks"]}
    assert {"CP = Ĉ", "CS = 0", "M ≻ 0", "CᵀC ⪯ M", "(A+BK)ᵀM + M(A+BK) ≺ −a1 M", "‖u‖ ≤ b"} <= names
    assert out["certificate"]["S"] == [[0.0], [1.0]]


def test_verify_text_shows_the_budget_split():
    r = gaas("verify", str(CONFIG / "case_study_1.yaml"))
    assert r.returncode == 0
    assert "0.0486435" in r.stdout and "0.0608044" in r.stdout and "verdict: PASS" in r.stdout


@pytest.mark.slow
def test_compare_case_study_2_with_plots(tmp_path):
    r = gaas("compare", str(CONFIG / "case_study_2.yaml"), "--json", "--plot", str(tmp_path))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    g, b = out["gaas"]["simulation"]["summary"], out["baseline"]["simulation"]["summary"]
    assert g["output_error_within_epsilon"] and not b["output_error_within_epsilon"]
    assert out["baseline"]["certified_epsilon"] > 0.5
    assert len(out["plots"]) == 3
    for p in out["plots"]:
        with open(p, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_simulate_sampled_mode():
    r = gaas("simulate", str(CONFIG / "case_study_1.yaml"), "--mode", "sampled", "--step", "0.05", "--json")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)["simulation"]
    assert s["summary"]["mode"] == "sampled" and s["summary"]["jumps"] == 3
    assert all(j["apriori_ok"] for j in s["jumps"])


def test_failing_verdict_exits_1(tmp_path):
    data = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    data["certificate"]["a1"] = 0.6          # above the largest a1 = 0.5422 of the paper's M, K
    path = tmp_path / "bad_a1.yaml"
    path.write_text(yaml.safe_dump(data))
    r = gaas("verify", str(path))
    assert r.returncode == 1
    assert "FAIL" in r.stdout and "verdict: FAIL" in r.stdout


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["controller"].update(gains=[1, 2]), "controller.gains: 3 thresholds need 4 gains, got 2"),
    (lambda d: d["concrete"].update(A=[[0, 1]]), "concrete.A: expected a square matrix, got 1x2"),
    (lambda d: d.update(extra=1), "extra: unknown key"),
])
def test_bad_input_exits_2_with_a_clear_message(tmp_path, edit, message):
    data = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    r = gaas("simulate", str(path))
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr


def test_missing_file_exits_2():
    r = gaas("verify", "no/such/file.yaml")
    assert r.returncode == 2 and "cannot read the scenario file" in r.stderr


@pytest.mark.slow
def test_synthesize_writes_a_scenario_that_verifies(tmp_path):
    out = tmp_path / "certified.yaml"
    r = gaas("synthesize", str(CONFIG / "case_study_1_synthesis.yaml"), "--json", "-o", str(out))
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["objective_value"] >= 0.25 and res["verification"]["passed"]
    assert res["a1_search"] and all("a1" in p for p in res["a1_search"])
    v = gaas("verify", str(out), "--json")
    assert v.returncode == 0, v.stderr
    assert json.loads(v.stdout)["verification"]["bounds"]["rate_bound"] == pytest.approx(res["objective_value"],
                                                                                           rel=1e-6)


@pytest.mark.slow
def test_infeasible_synthesis_exits_3(tmp_path):
    data = yaml.safe_load((CONFIG / "case_study_1_synthesis.yaml").read_text())
    # an unstable mode no input reaches: no stabilising K exists (SDP and the LQR seed both fail)
    data["concrete"].update(A=[[1, 0], [0, -1]], B=[[0], [1]], C=[[0, 1]])
    data["abstract_bounds"] = {"xhat_max": 1.0, "uhat_max": 1.0}
    data["input_bound"] = 100.0
    data["synthesis"].update(a1_range=[0.1, 1.0], a1_grid=3, a1_refine=0)
    path = tmp_path / "hard.yaml"
    path.write_text(yaml.safe_dump(data))
    r = gaas("synthesize", str(path))
    assert r.returncode == 3 and "a1 in [0.1, 1]" in r.stderr and "Traceback" not in r.stderr
