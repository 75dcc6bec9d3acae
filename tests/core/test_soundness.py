"""Issue 21: a verdict that proves what it prints, and its invariance.

`verify` may PASS only when ‖y − ŷ‖ ≤ ε(1 + η) with η ≤ ETA_MAX is proven. Guarded here: two certificates
that an older verify passed although the guarantee is false (CᵀC ⪯ M off by a factor √2 next to a huge M entry;
CS = 90 ε at ε = 1e-9) now FAIL on the right checks; every shipped certificate still passes; and the verdict
and the certified bounds do not depend on the units of the states, of the outputs (with ε) or of the inputs
(with b) — no tolerance in verify may be absolute where the quantity it tests scales.
"""

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_lyapunov

from gaas_ros.core import certificate as cf
from gaas_ros.core.certificate import Certificate
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.selection import select
from gaas_ros.core.systems import LTI, Problem
from gaas_ros.core.verification import ETA_MAX, verify

CONFIG = Path(__file__).resolve().parents[2] / "config"
OUTPUT = "‖y − ŷ‖ ≤ ε(1 + η)"


def counterexample_1() -> tuple[Problem, Certificate]:
    """CᵀC ⪯ M fails by 2 (M₁₁ = 0.5 < 1), hidden beside M₂₂ = 2e7; all else holds."""
    I2 = np.eye(2)
    problem = Problem(LTI(-I2, I2, [[1.0, 0.0]], "concrete"), LTI([[-1.0]], [[1.0]], [[1.0]], "abstract"),
                      0.5, 10.0, xhat_max=1.0, uhat_max=1.0)
    cert = Certificate(np.diag([0.5, 2e7]), np.zeros((2, 2)), 1.9, np.array([[1.0], [0.0]]), np.zeros((2, 1)),
                       np.array([[1.0], [0.0]]), np.zeros((2, 1)))
    return problem, cert


def counterexample_2(uhat_max: float | None = 1.0) -> tuple[Problem, Certificate]:
    """DC motor refined from an integrator at ε = 1e-9, with a real certificate whose S is off by 9e-8 in the
    output direction: CS û adds 90 ε to ‖y − ŷ‖ at ‖û‖ = 1."""
    A, B, C = np.array([[0.0, 1.0], [0.0, -10.0]]), np.array([[0.0], [5.0]]), np.array([[1.0, 0.0]])
    problem = Problem(LTI(A, B, C, "concrete"), LTI([[0.0]], [[1.0]], [[1.0]], "abstract"), 1e-9, 1e3,
                      uhat_max=uhat_max)
    sel = select(problem)
    K = np.array([[-1.2, 1.0]])                     # poles −2, −3: s² + (10 − 5k₂)s − 5k₁ = s² + 5s + 6
    Acl = A + B @ K
    M = solve_continuous_lyapunov(Acl.T, -np.eye(2))
    M *= 2 * float(np.linalg.eigvalsh(C @ np.linalg.inv(M) @ C.T).max())      # CᵀC ⪯ M/2
    a1 = 0.9 * cf.largest_decay_rate(problem.concrete, M, K)
    S = sel.SR[0].base.copy()
    S[0, 0] += 9e-8
    return problem, Certificate(M, K, a1, sel.P, sel.Q.base, sel.SR[1].base, S)


def test_counterexample_1_fails_on_the_output_metric_and_its_guarantee_is_false():
    problem, cert = counterexample_1()
    x0, xh0, uh0 = np.array([0.7, 0.0]), np.zeros(1), np.zeros(1)
    v = verify(problem, cert, initial=(x0, xh0, uh0))
    assert not v.passed
    ctc, out = v.check("CᵀC ⪯ M"), v.check(OUTPUT)
    assert not ctc.passed and not out.passed
    assert ctc.value == pytest.approx(np.sqrt(2) - 1, rel=1e-9) and "1.41421356" in ctc.detail
    assert out.value == pytest.approx(np.sqrt(2) - 1, rel=1e-9) and "0.707106781" in out.detail
    # what fails is only what is false: the rest of Assumption 4.1 and Thm 4.2 holds
    assert {c.name for c in v.checks if c.in_verdict and not c.passed} == {"CᵀC ⪯ M", OUTPUT}
    # the printed guarantee would be false: V_g ≤ ε at t0, and yet |y − ŷ| = 0.7 > ε
    assert v.check("V_g(x0, x̂0, û0) ≤ ε").passed
    assert cf.simulation_function(cert, x0, xh0, uh0) <= problem.epsilon
    y, yhat = problem.concrete.C @ x0, problem.abstract.C @ xh0
    assert np.linalg.norm(y - yhat) == pytest.approx(0.7) and np.linalg.norm(y - yhat) > problem.epsilon


def test_counterexample_2_fails_on_cs_by_its_share_of_epsilon():
    problem, cert = counterexample_2()
    base = verify(problem, Certificate(cert.M, cert.K, cert.a1, cert.P, cert.Q, cert.R, select(problem).SR[0].base))
    assert base.passed, base.failures()           # the certificate it is built from is a real one
    v = verify(problem, cert)
    cs = v.check("CS = 0")
    assert not v.passed and not cs.passed and not v.check(OUTPUT).passed
    assert cs.value == pytest.approx(90.0, rel=1e-6)
    assert v.bounds.eta == pytest.approx(90.0 + v.check("CᵀC ⪯ M").value, rel=1e-6)   # η sums the shares
    assert v.check("CᵀC ⪯ M").passed and v.check("CP = Ĉ").passed

    unbounded = verify(*counterexample_2(uhat_max=None))
    cs = unbounded.check("CS = 0")
    assert not unbounded.passed and not cs.passed and cs.value == np.inf
    assert "abstract_bounds.uhat_max" in cs.detail


SHIPPED = ["case_study_1.yaml", "case_study_2.yaml", "aggressive_gain.yaml", "step_commands.yaml",
           "examples/hill_frame.yaml", "examples/triple_integrator.yaml", "examples/two_mass.yaml",
           "examples/zero_at_zero.yaml", "case_study_1_synthesis.yaml", "examples/hill_frame_synthesis.yaml"]


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_certificates_still_pass(name):
    sc = load_scenario(CONFIG / name)
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    v = verify(problem, cert, rmax, sc.input_form, initial=sc.initial_state())
    print(f"{name}: η = {v.bounds.eta:.6g}")
    assert v.passed, v.failures()
    assert v.bounds.eta <= ETA_MAX and v.check(OUTPUT).value == v.bounds.eta


# --- invariance -------------------------------------------------------------------------------

def _scenario(name: str):
    sc = load_scenario(CONFIG / name)
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    return problem, cert, rmax, sc.initial_state(), True


def _counterexample(build, x0):
    problem, cert = build()
    return problem, cert, None, (np.asarray(x0, float), np.zeros(1), np.zeros(1)), False


CASES = {
    "case_study_1": _scenario("case_study_1.yaml"),
    "triple_integrator": _scenario("examples/triple_integrator.yaml"),
    "two_mass": _scenario("examples/two_mass.yaml"),
    "counterexample_1": _counterexample(counterexample_1, [0.7, 0.0]),
    "counterexample_2": _counterexample(counterexample_2, [0.0, 0.0]),
}
NMAX = max(case[0].concrete.n for case in CASES.values())
STATE_BOUNDS = ("rbar1", "rbar2", "rbar3", "rbar_max", "rate_bound", "rate_bound_full_budget", "largest_a1",
                "input_bound_exact", "jump_norm_allowance", "condition", "initial_value")


def test_invariance_cases_have_the_expected_verdicts():
    for name, (problem, cert, rmax, initial, passes) in CASES.items():
        assert verify(problem, cert, rmax, initial=initial).passed is passes, name


def _agree(v, w, scale: dict[str, float]):
    """Same verdict, check by check; each bound of `scale` (or STATE_BOUNDS, factor 1) equal to a relative 1e-6
    after its factor; η to 1e-9 absolute."""
    assert w.passed == v.passed
    assert {c.name: c.passed for c in w.checks if c.in_verdict} == {c.name: c.passed for c in v.checks
                                                                    if c.in_verdict}
    for key in STATE_BOUNDS:
        a, b = getattr(v.bounds, key) * scale.get(key, 1.0), getattr(w.bounds, key)
        # (ε − 2r̄max/a1)/r̄3 is 0 at the full budget up to the rounding of ε, relative to ε/r̄3
        allowance = key == "jump_norm_allowance" and b < np.inf
        atol = 1e-12 * w.bounds.drift_level / w.bounds.rbar3 if allowance else 0.0
        assert (a == b) or np.isclose(a, b, rtol=1e-6, atol=atol), (key, a, b)
    eta_v, eta_w = v.bounds.eta, w.bounds.eta
    assert eta_v == eta_w or abs(eta_v - eta_w) <= 1e-9 or abs(eta_v - eta_w) <= 1e-6 * abs(eta_v), (eta_v, eta_w)


def _problem(p: Problem, A, B, C, Ch=None, eps=None, b=None) -> Problem:
    a = p.abstract
    return Problem(LTI(A, B, C, "concrete"), LTI(a.A, a.B, a.C if Ch is None else Ch, "abstract"),
                   p.epsilon if eps is None else eps, p.input_bound if b is None else b, p.xhat_max, p.uhat_max)


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(sorted(CASES)), st.lists(st.integers(-6, 6), min_size=NMAX, max_size=NMAX))
def test_verdict_and_bounds_do_not_depend_on_the_units_of_the_states(name, ks):
    problem, cert, rmax, (x0, xh0, uh0), _ = CASES[name]
    c = problem.concrete
    t = 10.0 ** np.array(ks[:c.n], dtype=float)
    T, Ti = np.diag(t), np.diag(1 / t)
    scaled = _problem(problem, T @ c.A @ Ti, T @ c.B, c.C @ Ti)
    cert_t = Certificate(Ti @ cert.M @ Ti, cert.K @ Ti, cert.a1, T @ cert.P, cert.Q, cert.R, T @ cert.S)
    v = verify(problem, cert, rmax, initial=(x0, xh0, uh0))
    w = verify(scaled, cert_t, rmax, initial=(T @ x0, xh0, uh0))
    _agree(v, w, {})


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(sorted(CASES)), st.integers(-6, 6))
def test_verdict_and_bounds_do_not_depend_on_the_units_of_the_outputs(name, k):
    """C, Ĉ, ε → cC, cĈ, cε and M → c²M: V_g, r̄1..3, r̄max (a1ε/2 or given, then scaled) scale by c, so the
    rate bound, the input bound ε√λmax(K M⁻¹ Kᵀ), the jump allowance ‖δ‖ and η do not change."""
    problem, cert, rmax, initial, _ = CASES[name]
    s = 10.0 ** k
    p = problem.concrete
    scaled = _problem(problem, p.A, p.B, s * p.C, Ch=s * problem.abstract.C, eps=s * problem.epsilon)
    cert_s = Certificate(s * s * cert.M, cert.K, cert.a1, cert.P, cert.Q, cert.R, cert.S)
    v = verify(problem, cert, rmax, initial=initial)
    w = verify(scaled, cert_s, None if rmax is None else s * rmax, initial=initial)
    _agree(v, w, {"rbar1": s, "rbar2": s, "rbar3": s, "rbar_max": s, "initial_value": s})


@settings(max_examples=25, deadline=None)
@given(st.sampled_from(sorted(CASES)), st.integers(-6, 6))
def test_verdict_and_bounds_do_not_depend_on_the_units_of_the_inputs(name, k):
    """u → c u with b → c b (B → B/c, K, Q, R → cK, cQ, cR): V_g and the drift do not change, the input
    bound scales by c."""
    problem, cert, rmax, initial, _ = CASES[name]
    s = 10.0 ** k
    p = problem.concrete
    scaled = _problem(problem, p.A, p.B / s, p.C, b=s * problem.input_bound)
    cert_s = Certificate(cert.M, s * cert.K, cert.a1, cert.P, s * cert.Q, s * cert.R, cert.S)
    v = verify(problem, cert, rmax, initial=initial)
    w = verify(scaled, cert_s, rmax, initial=initial)
    _agree(v, w, {"input_bound_exact": s})
