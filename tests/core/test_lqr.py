"""The LQR-seeded certificate: each verifies on its own, the SDP is as good, synthesis falls back to it."""

import numpy as np

from gaas_ros.core import certificate as cf
from gaas_ros.core import synthesis
from gaas_ros.core.lqr import lqr_certificates
from gaas_ros.core.selection import select
from gaas_ros.core.synthesis import SynthesisOptions, synthesize
from gaas_ros.core.systems import LTI, Problem

FAST = SynthesisOptions(a1_grid=8, a1_refine=4)


def _independent_checks(problem: Problem, cert, eps: float) -> None:
    c = problem.concrete
    Acl = c.A + c.B @ cert.K
    assert np.linalg.eigvalsh(Acl.T @ cert.M + cert.M @ Acl + cert.a1 * cert.M).max() < 0          # eq. (4)
    assert np.linalg.eigvalsh(cert.M - c.C.T @ c.C).min() >= -1e-9                                   # CᵀC ⪯ M
    ke = eps * np.sqrt(np.linalg.eigvalsh(cert.K @ np.linalg.inv(cert.M) @ cert.K.T).max())
    drift = cf.domain_drift(float(np.linalg.norm(cert.Q, 2)), float(np.linalg.norm(cert.R, 2)),
                            problem.xhat_max or 0.0, problem.uhat_max or 0.0)
    assert ke + drift <= problem.input_bound * (1 + 1e-9)                                            # ‖u‖ ≤ b


def test_lqr_seeds_verify_and_the_sdp_is_as_good(paper_problem):
    sel = select(paper_problem)
    _, _, beta = synthesis._feedthrough_limits(paper_problem, sel)
    found = lqr_certificates(paper_problem, sel, beta, 1.0, None, (1e-3, 1e2))
    assert len(found) >= 5
    for _, cert, prob, report in found:
        assert report.passed
        _independent_checks(prob, cert, prob.epsilon)
    best_lqr = max(r.bounds.rate_bound for _, _, _, r in found)
    sdp = synthesize(paper_problem, FAST).objective_value
    # The SDP's feasible set at the seed's a1 holds the seed (and S is free there) up to its margins, and it
    # certifies (1 − SAMPLED_ROOM) of the decay rate it finds (room for a ZOH step): so the stated bound is
    # the seed's rate × (1 − SAMPLED_ROOM), less 1e-4 for the solver (measured 0.284357 against 0.284499).
    # 0.284216 is what the search gave on Clarabel before it followed untrusted SCS solves (issue 21).
    assert best_lqr > 0 and sdp >= best_lqr * (1 - synthesis.SAMPLED_ROOM) * (1 - 1e-4)
    assert sdp >= 0.284216
    print(f"case study 1: admissible ‖dû/dt‖ SDP {sdp:.4g}, best LQR seed {best_lqr:.4g}")


def test_synthesis_falls_back_to_lqr_when_every_sdp_fails(paper_problem, monkeypatch):
    # What Clarabel and SCS returned on the weakly controllable draw hypothesis found (session 3).
    monkeypatch.setattr(synthesis, "solve_problem", lambda prob, solver=None: f"{solver}:numerical_error")
    res = synthesize(paper_problem, FAST)
    assert res.verification.passed and res.objective_value > 0
    assert "seeded by LQR" in res.verification.notes[-1] and "numerical_error" in res.verification.notes[-1]
    assert len(res.trace) == FAST.a1_grid and all(v is None for _, v, _ in res.trace)
    _independent_checks(res.problem, res.certificate, res.problem.epsilon)
    eps = synthesize(paper_problem, SynthesisOptions(objective="min_epsilon", rate=0.01, a1_grid=8, a1_refine=4))
    assert eps.verification.passed and 0 < eps.objective_value == eps.problem.epsilon


def test_an_ill_conditioned_problem_the_sdp_fails_on_gets_a_certificate():
    # b = 3.0001 against a feedthrough R = −3 leaves 1e-4 for ‖K e‖ with ε = 0.01: M must be ~1e6. Every
    # SDP of the search returns a pair that is not Lyapunov; before the fallback this read "infeasible".
    concrete = LTI([[0.0, 1.0], [0.0, 3.0]], [[0], [1]], [[1, 0]], "concrete")
    abstract = LTI([[0]], [[1]], [[1]], "abstract")
    problem = Problem(concrete, abstract, 0.01, 3.0001, xhat_max=10.0, uhat_max=1.0)
    res = synthesize(problem, SynthesisOptions(a1_range=(0.1, 1.0), a1_grid=4, a1_refine=0))
    # no solve is trusted: none verifies, or its verified value is far from the SDP's own (never followed)
    assert all(v is None or "untrusted" in s for _, v, s in res.trace)
    assert any("not a Lyapunov pair" in s for _, _, s in res.trace)
    assert res.verification.passed and "seeded by LQR" in res.verification.notes[-1]
    _independent_checks(res.problem, res.certificate, res.problem.epsilon)
    assert 0 < res.objective_value < 1e-4          # the rate it admits is tiny, but it is a certificate
