"""Synthesis: beats the paper's certificate, both objectives, invariant zeros, infeasibility."""

from dataclasses import replace

import numpy as np
import pytest

from gaas_ros.core import certificate as cf, synthesis
from gaas_ros.core.controllers import Profile
from gaas_ros.core.errors import InfeasibleError, InputError
from gaas_ros.core.relation import Relation
from gaas_ros.core.selection import invariant_zero_at_zero, select
from gaas_ros.core.simulation import Initial, SimOptions, simulate
from gaas_ros.core.synthesis import SynthesisOptions, synthesize
from gaas_ros.core.systems import LTI, Problem
from gaas_ros.core.verification import verify


@pytest.fixture(scope="module")
def best(request):
    concrete = LTI([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], "concrete")
    abstract = LTI([[0]], [[1]], [[1]], "abstract")
    return synthesize(Problem(concrete, abstract, 0.5, 0.5690))


def test_synthesis_beats_the_paper_by_more_than_four_times(best):
    assert best.objective_value >= 0.25
    assert best.objective_value > 4 * 0.0608
    v = verify(best.problem, best.certificate)     # independent re-verification, plain numpy
    assert v.passed
    assert v.bounds.input_bound_exact <= 0.5690 * (1 + 1e-7)
    assert v.bounds.rate_bound == pytest.approx(best.objective_value)


def test_a_triangle_wave_at_the_certified_rate_keeps_epsilon_and_b(best):
    rho = best.objective_value
    # û rises and falls at ±rho (‖dû/dt‖ = rho everywhere but at the corners): the worst admissible drift.
    knots = [(0.0, [0.0])]
    for k in range(1, 9):
        knots.append((4.0 * k, [rho * 4.0 * (k % 2)]))
    res = simulate(Relation(best.problem, best.certificate, best.verification.bounds.rbar_max), Profile(1, 1, knots),
                   Initial(np.zeros(2), np.zeros(1)), SimOptions(duration=32, output_step=0.01))
    s = res.summary()
    assert s["max_rate"] == pytest.approx(rho)
    assert s["rbar_violations"] == 0
    assert s["max_output_error"] <= 0.5 and s["max_V"] <= 0.5
    assert s["max_input_norm"] <= 0.5690


def test_min_epsilon_for_the_papers_rate(paper_problem):
    res = synthesize(paper_problem, SynthesisOptions(objective="min_epsilon", rate=0.0608, a1_grid=12, a1_refine=8))
    assert res.objective_value < 0.5 / 4       # far below the paper's ε = 0.5 for the same rate
    v = verify(res.problem, res.certificate)
    assert v.passed and v.bounds.rate_bound >= 0.0608 * (1 - 1e-6)
    assert res.problem.epsilon == pytest.approx(res.objective_value)


@pytest.mark.slow
def test_drift_fraction_leaves_room_for_jumps(paper_problem):
    res = synthesize(paper_problem, SynthesisOptions(drift_fraction=0.8, a1_grid=10, a1_refine=4))
    b = res.verification.bounds
    assert b.jump_room == pytest.approx(0.1, rel=1e-6)
    assert b.jump_norm_allowance > 0


def _zero_at_zero_problem(uhat_max=0.1):
    # G(s) = s / (s + 1)²: an invariant zero at s = 0.
    concrete = LTI([[0, 1], [-1, -2]], [[0], [1]], [[0, 1]], "concrete")
    abstract = LTI([[-1]], [[1]], [[1]], "abstract")
    return Problem(concrete, abstract, 1.0, 10.0, xhat_max=5.0, uhat_max=uhat_max)


@pytest.mark.slow
def test_invariant_zero_at_zero_is_detected_and_handled():
    problem = _zero_at_zero_problem()
    assert invariant_zero_at_zero(problem.concrete)
    sel = select(problem)
    assert sel.pq_exact and not sel.sr_exact and sel.invariant_zero_at_zero
    assert any("invariant zero at zero" in n for n in sel.notes)
    res = synthesize(problem, SynthesisOptions(a1_grid=10, a1_refine=4))
    b = res.verification.bounds
    assert b.rbar2 > 0 and res.verification.passed
    # The budget holds: r̄2 ‖û‖max + r̄3 ρ ≤ a1 ε / 2.
    assert b.rbar2 * 0.1 + b.rbar3 * b.rate_bound <= res.certificate.a1 * 0.5 * (1 + 1e-9)


def test_invariant_zero_needs_an_input_bound():
    with pytest.raises(InputError, match="uhat_max"):
        synthesize(replace(_zero_at_zero_problem(), uhat_max=None))


def test_infeasible_problem_says_what_was_tried():
    # An unstable mode (eigenvalue 1) that no input reaches: no K makes A + BK Hurwitz.
    concrete = LTI([[1.0, 0.0], [0.0, -1.0]], [[0], [1]], [[0, 1]], "concrete")
    abstract = LTI([[0]], [[1]], [[1]], "abstract")
    problem = Problem(concrete, abstract, 0.1, 100.0, xhat_max=1.0, uhat_max=1.0)
    with pytest.raises(InfeasibleError) as err:
        synthesize(problem, SynthesisOptions(a1_range=(0.1, 1.0), a1_grid=4, a1_refine=0))
    msg = str(err.value)
    assert "a1 in [0.1, 1]" in msg and "solver status" in msg and "no LQR-seeded certificate verifies" in msg


def test_options_are_validated():
    with pytest.raises(InputError, match="synthesis.rate"):
        SynthesisOptions(objective="min_epsilon")
    with pytest.raises(InputError, match="a1_range"):
        SynthesisOptions(a1_range=(1.0, 0.5))
    with pytest.raises(InputError, match="objective"):
        SynthesisOptions(objective="fastest")


@pytest.mark.slow
def test_scs_fallback_solver_also_certifies(paper_problem):
    res = synthesize(paper_problem, SynthesisOptions(solver="scs", a1_grid=6, a1_refine=2))
    assert res.verification.passed and res.objective_value > 0.0608
    assert any(s.startswith("SCS:") for _, _, s in res.trace)


def _two_mass_problem() -> Problem:
    # Two masses (1 kg), spring 4, damper 0.4, force on mass 1, y = position of mass 2; abstract: rigid body.
    A = [[0, 1, 0, 0], [-4, -0.4, 4, 0.4], [0, 0, 0, 1], [4, 0.4, -4, -0.4]]
    concrete = LTI(A, [[0], [1], [0], [0]], [[0, 0, 1, 0]], "concrete")
    abstract = LTI([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], "abstract")
    return Problem(concrete, abstract, 0.2, 5.0, xhat_max=None, uhat_max=1.0)


@pytest.mark.slow
def test_exact_selection_leaves_no_rounding_noise_that_would_demand_xhat_max():
    # lstsq gave Q ~ 4e-16 and AP − PÂ + BQ ~ 4e-16: counted as ≠ 0, synthesis asked for xhat_max
    # (InputError) and, with it, put a spurious r̄1‖x̂‖ into the budget.
    problem = _two_mass_problem()
    sel = select(problem)
    assert sel.pq_exact and sel.sr_exact
    assert not np.any(sel.Q.base)
    np.testing.assert_allclose(sel.P, [[1, 0], [0, 1], [1, 0], [0, 1]], atol=1e-14)
    res = synthesize(problem, SynthesisOptions(a1_grid=6, a1_refine=3))
    b = res.verification.bounds
    assert res.verification.passed and b.rbar1 == 0 and b.rbar2 == 0 and b.rate_bound > 0.5


@pytest.mark.slow
def test_min_epsilon_is_tight_when_rbar2_is_positive():
    # The SDP bounds r̄2‖û‖ + r̄3ρ by Cauchy–Schwarz; without the exact re-evaluation at the solution the
    # reported ε was larger than the same (M, K, a1) certifies (its admissible rate came out ≈ 3 instead of 0.5).
    problem = _zero_at_zero_problem(uhat_max=1.0)
    res = synthesize(problem, SynthesisOptions(objective="min_epsilon", rate=0.5, a1_grid=6, a1_refine=4))
    b = res.verification.bounds
    assert res.verification.passed and b.rbar2 > 0
    assert b.rate_bound == pytest.approx(0.5, rel=1e-6)
    # Sound: û ≡ 1 is admissible and drives ŷ → 1, which y (a velocity against a spring) cannot hold with bounded u.
    assert res.objective_value >= 1.0


def test_min_epsilon_on_an_exact_relation_keeps_a_positive_epsilon():
    """r̄1 = r̄2 = r̄3 = 0 (the abstraction is the plant): the tight ε of the drift is 0, which is no ε."""
    c = LTI([[0]], [[1]], [[1]], "c")
    res = synthesize(Problem(c, c, 0.5, 2.0, 1.0, 1.0), SynthesisOptions("min_epsilon", rate=1.0, a1_grid=3,
                                                                         a1_refine=0))
    assert res.verification.passed and res.problem.epsilon > 0


def test_a_small_real_residual_is_not_taken_for_rounding():
    """Rounding is judged per entry against that entry's own products: a residual of 1e-7 in a row where no
    term is large stays (r̄1 > 0), although another row has terms of 1e6."""
    from gaas_ros.core.certificate import Certificate

    p = Problem(LTI([[1e6, 0], [0, 0]], [[1], [0]], [[1, 0]], "c"), LTI([[1e-7]], [[1]], [[1]], "a"), 1.0, 10.0,
                1.0, 1.0)
    cert = Certificate.build(p, np.eye(2), [[0, 0]], 0.1, [[1], [1]], [[-1e6]], [[0]], [[0], [0]])
    assert cf.rbar1(p, cert) == pytest.approx(np.sqrt(2) * 1e-7, rel=1e-6)


def test_an_unbounded_rate_certifies_the_decay_rate_its_pair_has():
    """S = 0 and r̄1 = r̄2 = 0 (an oscillator abstracted by itself): every rate is admissible at every a1, so
    the a1 searched for says nothing; the certificate's a1 is the decay rate of its (M, K), not the bottom
    of the range (it was 0.01 where (M, K) support 0.699)."""
    c = LTI([[0, 1], [-1, 0]], [[0], [1]], [[1, 0]], "concrete")
    a = LTI([[0, 1], [-1, 0]], [[0], [1]], [[1, 0]], "abstract")
    res = synthesize(Problem(c, a, 0.2, 2.0, xhat_max=1.0, uhat_max=1.0), SynthesisOptions(a1_range=(0.01, 100)))
    assert res.objective_value == np.inf and not np.any(res.certificate.S)
    real = cf.largest_decay_rate(c, res.certificate.M, res.certificate.K)
    assert res.certificate.a1 == pytest.approx(real * (1 - synthesis.SAMPLED_ROOM), rel=1e-9)
    assert res.certificate.a1 > 10 * 0.01 and res.verification.passed


@pytest.mark.parametrize("b, polished", [(100.0, True), (3.0, False)])
@pytest.mark.slow
def test_q_is_the_papers_minimiser_at_the_final_m_where_it_fits_the_input_bound(b, polished):
    """Velocity output (r̄1 > 0): the SDP picks Q with its W-variables; at the final M the paper's minimiser
    (eq. linear QRS select 1) replaces it where that verifies. At b = 3 it does not fit ‖u‖ ≤ b (‖Q‖ x̂max
    enters it), and the informational check says why."""
    c = LTI([[0, 1], [0, -1]], [[0], [1]], [[0, 1]], "concrete")
    a = LTI([[0]], [[1]], [[1]], "abstract")
    res = synthesize(Problem(c, a, 0.5, b, xhat_max=0.02, uhat_max=1.0))
    check = res.verification.check("Q minimises ‖M^{1/2}(AP − PÂ + BQ)‖")
    assert res.verification.passed and res.verification.bounds.rbar1 > 0
    assert check.passed == polished
    if not polished:
        assert "may not fit the input bound" in check.detail
