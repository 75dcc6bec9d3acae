"""Synthesis with a declared disturbance x' = Ax + Bu + Ew, ‖w‖ ≤ w̄ (docs/robustness.md): r̄_w w̄ in the SDP's
budget (max_rate, min_epsilon), the objective max_disturbance, and its LQR fallback. Real cvxpy/Clarabel, with
a narrow a1 range and few refinement steps to stay fast."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gaas_ros.core import certificate as cf, synthesis
from gaas_ros.core.errors import InputError
from gaas_ros.core.lqr import lqr_certificates
from gaas_ros.core.scenario import load_scenario, write_certified
from gaas_ros.core.selection import select
from gaas_ros.core.synthesis import SynthesisOptions, synthesize
from gaas_ros.core.verification import verify

CASE_1 = Path(__file__).resolve().parents[2] / "gaas_ros" / "config" / "case_study_1_synthesis.yaml"
FAST = SynthesisOptions(a1_range=(0.5, 8.0), a1_grid=3, a1_refine=2)
CHEAP = SynthesisOptions(a1_range=(1.5, 2.0), a1_grid=2, a1_refine=0)   # two SDPs: where the value is not tested
DISTURBANCE_CHECK = "r̄1‖x̂‖ + r̄2‖û‖ + r̄_w w̄ ≤ r̄max"
RATE = 0.25
W_BAR = 0.01


@pytest.fixture(scope="module")
def case_1():
    return load_scenario(CASE_1)


@pytest.fixture(scope="module")
def plain(case_1):
    return synthesize(case_1.problem, FAST)


@pytest.fixture(scope="module")
def most_w(case_1):
    return synthesize(case_1.problem, replace(FAST, objective="max_disturbance", rate=RATE))


def test_a_zero_bound_changes_nothing(case_1, plain):
    zero = synthesize(case_1.problem.with_disturbance_bound(0.0), FAST)
    assert zero.objective_value == plain.objective_value
    np.testing.assert_array_equal(zero.certificate.M, plain.certificate.M)
    assert zero.verification.check(DISTURBANCE_CHECK).passed          # declared, so checked: w̄ = 0 takes nothing
    with pytest.raises(KeyError):
        plain.verification.check(DISTURBANCE_CHECK)


@pytest.mark.slow
def test_max_rate_leaves_r_w_w_bar_to_the_disturbance(case_1, plain):
    res = synthesize(case_1.problem.with_disturbance_bound(W_BAR), FAST)
    b = res.verification.bounds
    assert res.problem.w_bar == W_BAR and b.w_bar == W_BAR
    assert 0 < res.objective_value < plain.objective_value
    v = verify(res.problem, res.certificate, rbar_max=b.rbar_max)           # independent re-verification
    assert v.passed and v.check(DISTURBANCE_CHECK).passed
    assert v.bounds.rate_bound == pytest.approx(res.objective_value)
    # the budget: r̄3 ρ + r̄_w w̄ ≤ r̄max = a1 ε / 2
    assert b.rbar3 * res.objective_value + b.rbar_w * W_BAR <= cf.drift_budget(res.certificate.a1, 0.5) * (1 + 1e-9)


@pytest.mark.slow
def test_max_disturbance_on_case_study_1(case_1, most_w):
    w = most_w.objective_value
    assert w > 0 and most_w.problem.w_bar == w
    np.testing.assert_array_equal(most_w.problem.disturbance.E, np.eye(2))     # none declared: E = I
    rmax = most_w.verification.bounds.rbar_max
    v = verify(most_w.problem, most_w.certificate, rbar_max=rmax, rate=RATE)
    assert v.passed and v.check(DISTURBANCE_CHECK).passed
    assert v.bounds.rate_bound >= RATE and v.bounds.w_bar_max_at_rate >= w
    assert v.bounds.w_bar_max_at_rate == pytest.approx(w, rel=1e-6)           # tight: the certificate's largest
    # 5 % more w̄ leaves less than the rate; 5 % beyond what the certificate tolerates at all fails the check.
    more = verify(most_w.problem.with_disturbance_bound(1.05 * w), most_w.certificate, rbar_max=rmax, rate=RATE)
    assert more.bounds.rate_bound < RATE
    held = v.bounds.w_bar_max_held
    over = verify(most_w.problem.with_disturbance_bound(1.05 * held), most_w.certificate, rbar_max=rmax)
    assert not over.passed and not over.check(DISTURBANCE_CHECK).passed


@pytest.mark.slow
def test_max_disturbance_and_max_rate_agree(case_1, most_w):
    """max_rate at the w̄ that max_disturbance certified at RATE admits about RATE (the two are one budget)."""
    back = synthesize(most_w.problem, FAST)
    assert back.verification.passed
    assert back.objective_value == pytest.approx(RATE, rel=0.05)


def test_max_disturbance_is_written_with_its_w_bar(case_1, most_w, tmp_path):
    out = tmp_path / "certified.yaml"
    write_certified(case_1.source, most_w.problem, most_w.certificate, out)
    sc = load_scenario(out)
    assert sc.problem.w_bar == most_w.objective_value and sc.synthesis is None
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    assert verify(problem, cert, rbar_max=rmax, rate=RATE).passed


def test_max_disturbance_needs_a_rate():
    with pytest.raises(InputError, match="synthesis.rate: max_disturbance"):
        SynthesisOptions(objective="max_disturbance")


def test_max_disturbance_ignores_the_declared_bound(case_1):
    opts = replace(CHEAP, objective="max_disturbance", rate=RATE)
    declared = synthesize(case_1.problem.with_disturbance_bound(5.0), opts)
    assert declared.objective_value == synthesize(case_1.problem, opts).objective_value > 0


@pytest.mark.slow
def test_min_epsilon_grows_with_the_disturbance(paper_problem):
    opts = SynthesisOptions(objective="min_epsilon", rate=0.0608, a1_range=(0.1, 10.0), a1_grid=3, a1_refine=2)
    without = synthesize(paper_problem, opts)
    with_w = synthesize(paper_problem.with_disturbance_bound(0.05), opts)
    assert with_w.objective_value > without.objective_value
    v = verify(with_w.problem, with_w.certificate)
    assert v.passed and v.check(DISTURBANCE_CHECK).passed and v.bounds.rate_bound >= 0.0608 * (1 - 1e-6)


def test_lqr_seeds_for_max_disturbance(case_1):
    problem = case_1.problem.with_disturbance_bound(0.0)
    sel = select(problem)
    _, _, beta = synthesis._feedthrough_limits(problem, sel)
    found = lqr_certificates(problem, sel, beta, 1.0, None, (1e-3, 1e2), disturbance_at=0.1)
    assert found
    for _, cert, prob, report in found:
        assert prob.w_bar > 0 and report.passed and report.bounds.rate_bound >= 0.1
        assert report.bounds.w_bar_max_at_rate == pytest.approx(prob.w_bar, rel=1e-6)


def test_lqr_fallback_certifies_its_w_bar(case_1):
    problem = case_1.problem.with_disturbance_bound(0.0)
    sel = select(problem)
    _, _, beta = synthesis._feedthrough_limits(problem, sel)
    opts = replace(FAST, objective="max_disturbance", rate=0.1)
    res = synthesis._lqr_fallback(problem, sel, opts, beta, [(1.0, None, "CLARABEL:numerical_error")], 0)
    assert res is not None and "seeded by LQR" in res.verification.notes[-1]
    assert res.objective_value == res.problem.w_bar > 0
    v = verify(res.problem, res.certificate, rbar_max=res.verification.bounds.rbar_max, rate=0.1)
    assert v.passed and v.bounds.rate_bound >= 0.1


def test_gaas_synthesize_max_disturbance(tmp_path, capsys):
    import yaml

    from gaas_ros import cli

    data = yaml.safe_load(CASE_1.read_text())
    data["synthesis"].update(a1_range=list(CHEAP.a1_range), a1_grid=CHEAP.a1_grid, a1_refine=CHEAP.a1_refine)
    src, out = tmp_path / "case_1.yaml", tmp_path / "certified.yaml"
    src.write_text(yaml.safe_dump(data))
    code = cli.main(["synthesize", str(src), "--objective", "max_disturbance", "--rate", str(RATE), "-o", str(out)])
    text = capsys.readouterr().out
    assert code == 0 and "largest w̄ at ‖dû/dt‖ = 0.25 = " in text
    assert "largest w̄ tolerated at ‖dû/dt‖ = 0.25" in text and "r̄_w = ‖M^½ E‖" in text
    w = load_scenario(out).problem.w_bar
    assert w > 0 and f"{w:.6g}" in text.splitlines()[0]
    assert cli.main(["verify", str(out)]) == 0
    text = capsys.readouterr().out
    assert DISTURBANCE_CHECK in text and "declared w̄ (‖w‖ ≤ w̄)" in text
    assert cli.main(["verify", str(CASE_1.with_name("case_study_1.yaml"))]) == 0      # none declared: no rows
    text = capsys.readouterr().out
    assert "r̄_w" not in text and DISTURBANCE_CHECK not in text
