"""`verify` reproduces every number of the paper's case study (Section 5)."""

import numpy as np
import pytest

from gaas_ros.core import certificate as cf
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.selection import select
from gaas_ros.core.verification import verify

from paths import CONFIG


def test_selection_gives_the_papers_P_Q_R_S(paper_problem):
    sel = select(paper_problem)
    assert sel.pq_exact and sel.sr_exact and not sel.invariant_zero_at_zero
    np.testing.assert_allclose(sel.P, [[1], [0]], atol=1e-12)
    np.testing.assert_allclose(sel.Q.base, [[0]], atol=1e-12)
    np.testing.assert_allclose(sel.SR[0].base, [[0], [1]], atol=1e-12)
    np.testing.assert_allclose(sel.SR[1].base, [[0]], atol=1e-12)
    assert sel.SR[0].basis == ()      # the Remark's solution is unique here


def test_every_condition_and_bound_of_the_case_study(paper_problem, paper_cert):
    v = verify(paper_problem, paper_cert, rbar_max=0.1)
    assert v.passed
    lyap = v.check("(A+BK)ᵀM + M(A+BK) ≺ −a1 M")
    # the value is λmax of the pencil (L, M): a1 − (the largest a1 of this M, K), negative where the LMI holds
    assert lyap.passed and lyap.value == pytest.approx(0.5 - 0.542151, abs=1e-6)
    assert v.check("CᵀC ⪯ M").passed
    b = v.bounds
    assert b.largest_a1 == pytest.approx(0.542151, abs=1e-6)
    assert b.rbar1 == 0 and b.rbar2 == 0
    assert b.rbar3 == pytest.approx(2.0558, abs=5e-5)
    assert b.input_bound_paper == pytest.approx(0.5690, abs=5e-5)
    assert b.input_bound_exact == pytest.approx(0.422054, abs=1e-6)
    assert b.input_bound_exact < b.input_bound_paper
    # The paper's 0.0486 is r̄max/r̄3 for r̄max = 0.1; the whole budget gives a1 ε/(2 r̄3) = 0.0608.
    assert b.rate_bound == pytest.approx(0.0486, abs=5e-5)
    assert b.rate_bound_full_budget == pytest.approx(0.0608, abs=5e-5)
    assert b.rate_bound_full_budget == pytest.approx(0.5 * 0.5 / (2 * b.rbar3))
    assert b.drift_level == pytest.approx(0.4) and b.jump_room == pytest.approx(0.1)
    assert b.jump_norm_allowance == pytest.approx(0.0486, abs=5e-5)


def test_full_budget_is_the_default(paper_problem, paper_cert):
    b = verify(paper_problem, paper_cert).bounds
    assert b.rbar_max == pytest.approx(0.125) and b.jump_room == pytest.approx(0.0, abs=1e-15)
    assert b.rate_bound == pytest.approx(b.rate_bound_full_budget)


def test_lmi_fails_above_the_largest_a1(paper_problem, paper_cert):
    from dataclasses import replace
    bad = replace(paper_cert, a1=0.55)
    v = verify(paper_problem, bad)
    assert not v.check("(A+BK)ᵀM + M(A+BK) ≺ −a1 M").passed
    assert not v.passed


def test_paper_input_form_is_reported_and_used_when_asked(paper_problem, paper_cert):
    v = verify(paper_problem, paper_cert, rbar_max=0.1, input_form="paper")
    check = v.check("‖u‖ ≤ b")
    # b = 0.5690 is the paper's rounded value of its own bound 0.569038: the paper form exceeds it.
    assert check.value == pytest.approx(0.569038, abs=1e-6)
    assert "paper:" in check.detail and v.bounds.input_form == "paper"


def test_admissible_first_jump_follows_omega(paper_problem, paper_cert):
    x0, xh0, u0 = np.array([40.0, 0.0]), np.array([40.1]), np.array([-0.0401])
    v = verify(paper_problem, paper_cert, rbar_max=0.1, initial=(x0, xh0, u0))
    v0 = cf.simulation_function(paper_cert, x0, xh0, u0)
    assert v.bounds.initial_value == pytest.approx(v0)
    tau = 100.0
    omega = np.exp(-0.25 * tau) * v0 + (1 - np.exp(-0.25 * tau)) * 0.4
    assert v.bounds.admissible_jump(tau, 0.0, 0.5, 0.5) == pytest.approx(0.5 - omega)


def test_case_study_1_scenario_verifies():
    sc = load_scenario(CONFIG / "case_study_1.yaml")
    resolved = sc.resolve()
    assert resolved.synthesis is None and resolved.rbar_max == 0.1
    v = verify(resolved.problem, resolved.cert, rbar_max=resolved.rbar_max, initial=sc.initial_state())
    assert v.passed and v.bounds.initial_value < 0.5
