"""cvxpy (0.8 s to import) is loaded only to synthesize: a process that runs on a given certificate,
as every node does, never loads it, nor core/synthesis.py or core/sdp.py; nor do `gaas verify`,
`gaas simulate`, `gaas compare` (the baseline, one abstract input) and `gaas max-step` of such a scenario.

Each check runs in a fresh interpreter, so nothing imported by the test process counts.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from paths import CONFIG

SOLVER_MODULES = ("cvxpy", "gaas_ros.core.synthesis", "gaas_ros.core.sdp")


def _run(code: str) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_given_certificate_is_read_verified_and_run_without_the_solver() -> None:
    result = _run(f"""
import json, sys
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.verification import verify
from gaas_ros.core.baseline import baseline_certificate
import gaas_ros.ros.interface_node, gaas_ros.ros.planner_node, gaas_ros.ros.plant_node
import gaas_ros.ros.graph_tools, gaas_ros.bag.recorder, gaas_ros.bag.tools, gaas_ros.launcher
scenario = load_scenario({str(CONFIG / "case_study_1.yaml")!r})
resolved = scenario.resolve()
report = verify(resolved.problem, resolved.cert, rbar_max=resolved.rbar_max)
baseline_certificate(resolved.problem, resolved.cert)                  # the interface's --method baseline
x0, xhat0, uhat0 = scenario.initial_state()
import contextlib, io
from gaas_ros.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    for command in ("verify", "simulate", "compare", "max-step"):
        extra = ["--duration", "20"] if command in ("simulate", "compare") else []
        code = main([command, {str(CONFIG / "case_study_1.yaml")!r}] + extra)
        assert code == 0, (command, code)
print(json.dumps({{"passed": report.passed, "synthesized": resolved.synthesis is not None, "uhat0": list(uhat0),
                   "loaded": [m for m in {SOLVER_MODULES!r} if m in sys.modules]}}))
""")
    assert result["passed"] and not result["synthesized"]
    assert result["uhat0"] == pytest.approx([-0.0401])        # û(t0) = −k̂ x̂(t0) of the paper's case study
    assert result["loaded"] == [], f"loaded without a synthesis: {result['loaded']}"


@pytest.mark.slow
def test_a_synthesis_scenario_loads_the_solver_only_when_resolved() -> None:
    result = _run(f"""
import json, sys, yaml
from gaas_ros.core.scenario import parse_scenario
path = {str(CONFIG / "case_study_1_synthesis.yaml")!r}
data = yaml.safe_load(open(path))
data["synthesis"].update(a1_grid=3, a1_refine=0)     # a short search: the point is what gets imported
scenario = parse_scenario(data, source=path)
before = [m for m in {SOLVER_MODULES!r} if m in sys.modules]
synthesis = scenario.resolve().synthesis
after = [m for m in {SOLVER_MODULES!r} if m in sys.modules]
print(json.dumps({{"before": before, "after": after, "passed": synthesis.verification.passed,
                   "given": scenario.certificate is not None}}))
""")
    assert result["before"] == [] and not result["given"]
    assert "cvxpy" in result["after"] and "gaas_ros.core.synthesis" in result["after"]
    assert result["passed"]
