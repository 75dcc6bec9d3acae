"""Sampled-data certificate (core/sampled.py, docs/sampled_data.md): limits, rigour of the sup bounds, and
validation against exact zero-order-hold runs sampled densely between the samples."""

import numpy as np
import pytest

from gaas_ros.core import certificate as cf
from gaas_ros.core.baseline import baseline_certificate
from gaas_ros.core.certificate import Certificate
from gaas_ros.core.controllers import Profile
from gaas_ros.core.errors import InputError
from gaas_ros.core.jumps import JumpMonitor
from gaas_ros.core.relation import Relation
from gaas_ros.core.sampled import DEFAULT_JUMP_FRACTION, max_step, sampled_certificate
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.simulation import Initial, SimOptions, simulate, zoh

from paths import CONFIG

RMAX = 0.1   # the paper's split


def _case1():
    sc = load_scenario(CONFIG / "case_study_1.yaml")
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    return sc, problem, cert, rmax


def dense_run(problem, cert, ctl, x0, xh0, h, duration, rmax, per_step=8, governor=None):
    """The ZOH loop at step h, with V_g and ‖y − ŷ‖ also between samples: x(t_k + s) = Φ(s) x_k + Γ(s) u_k
    exactly; x̂, û at the same instants from the (exact, plant-independent) abstract side of a continuous run
    (an a-priori governor with step h governs both alike)."""
    s = simulate(Relation(problem, cert, rmax), ctl, Initial(x0, xh0),
                 SimOptions(duration=duration, mode="sampled", step=h), governor=governor)
    ab = simulate(Relation(problem, cert, rmax), ctl, Initial(x0, xh0),
                  SimOptions(duration=duration, mode="continuous", output_step=h / per_step, step=h),
                  governor=governor)
    k = np.clip(np.floor(ab.t / h + 1e-9).astype(int), 0, s.t.size - 1)
    off = np.round(ab.t - s.t[k], 12)
    x = np.empty((ab.t.size, problem.concrete.n))
    for o in np.unique(off):
        Phi, Gam = zoh(problem.concrete.A, problem.concrete.B, o) if o > 0 else (np.eye(problem.concrete.n), 0 * problem.concrete.B)
        sel = off == o
        x[sel] = s.x[k[sel]] @ Phi.T + s.u[k[sel]] @ Gam.T
    V = cf.simulation_function(cert, x, ab.xhat, ab.uhat)
    err = np.linalg.norm(x @ problem.concrete.C.T - ab.xhat @ problem.abstract.C.T, axis=1)
    return s, V, err


def bad_case(problem, cert, rmax, h, fraction, t_jump=30.0, duration=40.0, sign=-1.0):
    """The worst admissible input of docs/sampled_data.md §8: a ramp at the rate bound (r̄ = r̄max throughout,
    pushing e along S), and at a time just after a sample one jump in the same direction using the fraction f
    of the Corollary's settled allowance ε − 2r̄max/a1. Starts from e = 0."""
    L, r3 = cf.drift_level(rmax, cert.a1), cf.rbar3(cert)
    rate = cf.rate_bound(cf.rbar1(problem, cert), cf.rbar2(problem, cert), r3, rmax, problem.xhat_max,
                         problem.uhat_max)
    tj = (np.floor(t_jump / h) + 1e-3) * h
    d = sign * fraction * (problem.epsilon - L) / r3
    u1 = sign * rate * tj
    knots = [(0.0, [0.0]), (tj, [u1]), (tj, [u1 + d]), (duration, [u1 + d + sign * rate * (duration - tj)])]
    return Profile(1, 1, knots), np.zeros(2), np.zeros(1)


def in_sampled_class(cert, eps, rmax, v0, jumps, f) -> bool:
    """The admission rule of docs/sampled_data.md §1: the propagated check with every size scaled by 1/f
    (a JumpMonitor on S/f), replayed on the jumps of a run."""
    scaled = Certificate(cert.M, cert.K, cert.a1, cert.P, cert.Q, cert.R, cert.S / f)
    monitor = JumpMonitor(scaled, eps, rmax, 0.0, v0)
    return all(monitor.check(j.t, np.array(j.delta)).apriori_ok for j in jumps)


# --- limits and rigour ----------------------------------------------------------------------------

def test_h_to_zero_converges_to_the_continuous_bound(paper_problem, paper_cert):
    a_best = cf.largest_decay_rate(paper_problem.concrete, paper_cert.M, paper_cert.K)
    errors = []
    for h in (1e-2, 1e-3, 1e-4):
        s = sampled_certificate(Relation(paper_problem, paper_cert, RMAX), h, 0.0)
        assert s.holds
        assert (1 - s.contraction) / h == pytest.approx(a_best / 2, rel=20 * h)       # ρ = 1 − h a1*/2 + O(h²)
        assert 1 <= s.intersample_gain <= 1 + 5 * h and 1 <= s.jump_gain <= 1 + 5 * h
        errors.append(abs(s.drift_level - cf.drift_level(RMAX, a_best)))
    assert errors[0] > errors[1] > errors[2] and errors[2] < 1e-4                        # → 2 r̄max / a1*
    # at its own largest a1 the certificate's continuous bound is 2 r̄max/a1 and the whole Corollary allowance
    tight = Certificate(paper_cert.M, paper_cert.K, a_best * (1 - 1e-9), paper_cert.P, paper_cert.Q,
                        paper_cert.R, paper_cert.S)
    s = sampled_certificate(Relation(paper_problem, tight, RMAX), 1e-5, 0.0)
    assert s.drift_level == pytest.approx(s.continuous_drift_level, rel=1e-4)
    assert s.jump_fraction_certified == pytest.approx(1.0, abs=1e-3)


def test_sup_bounds_dominate_dense_exact_evaluation(paper_problem, paper_cert):
    h = 0.2
    s = sampled_certificate(Relation(paper_problem, paper_cert, RMAX), h, 0.0)
    A, B = paper_problem.concrete.A, paper_problem.concrete.B
    Mh = cf.sqrtm_psd(paper_cert.M)
    Mhi = np.linalg.inv(Mh)
    MSp = np.linalg.pinv(Mh @ paper_cert.S)
    g, j, m0 = [], [], []
    for t in np.linspace(0, h, 2001):
        Phi, Gam = zoh(A, B, t) if t > 0 else (np.eye(2), 0 * B)
        g.append(np.linalg.norm(Mh @ (Phi + Gam @ paper_cert.K) @ Mhi, 2))
        j.append(np.linalg.norm(Mh @ (Phi @ paper_cert.S + Gam @ paper_cert.R) @ MSp, 2))
        m0.append(np.linalg.norm(Mh @ Phi @ Mhi, 2))
    assert max(g) <= s.intersample_gain and max(j) <= s.jump_gain
    assert s.contraction == pytest.approx(g[-1], rel=1e-12)
    assert RMAX * np.trapezoid(m0, dx=h / 2000) <= s.intersample_drift <= 1.01 * RMAX * np.trapezoid(m0, dx=h / 2000)


def test_unstable_held_loop_is_never_certified(paper_problem, paper_cert):
    """‖Φ + ΓK‖_M ≥ spectral radius, so once the ZOH loop is unstable the check must fail (independent of W)."""
    A, B, K = paper_problem.concrete.A, paper_problem.concrete.B, paper_cert.K
    for h in np.linspace(1.5, 3.0, 7):
        Phi, Gam = zoh(A, B, h)
        if max(abs(np.linalg.eigvals(Phi + Gam @ K))) > 1:
            s = sampled_certificate(Relation(paper_problem, paper_cert, RMAX), h, 0.0)
            assert not s.holds and s.contraction > 1 and s.dominant == "contraction"


def test_missing_bounds_and_unbounded_jumps_are_named(paper_problem, paper_cert):
    cert_b = baseline_certificate(paper_problem, paper_cert)        # S = 0, R ≠ 0: û may move at any rate
    s = sampled_certificate(Relation(paper_problem, cert_b, 0.05), 0.01, 0.0)
    assert not s.holds and any("‖dû/dt‖" in n for n in s.notes)
    with pytest.raises(InputError, match="step"):
        sampled_certificate(Relation(paper_problem, paper_cert, RMAX), 0.0, 0.0)
    with pytest.raises(InputError, match="jump-fraction"):
        sampled_certificate(Relation(paper_problem, paper_cert, RMAX), 0.1, 0.0, jump_fraction=-1)


@pytest.mark.slow
def test_max_step_is_the_edge_of_the_certified_range(paper_problem, paper_cert):
    tol = 1e-3
    m = max_step(Relation(paper_problem, paper_cert, RMAX), 0.0, tol=tol)
    assert m.h_star is not None and not m.capped and m.at_h_star.holds
    assert not sampled_certificate(Relation(paper_problem, paper_cert, RMAX), m.h_star * (1 + 2 * tol), 0.0).holds
    fewer = max_step(Relation(paper_problem, paper_cert, RMAX), 0.0, jump_fraction=0.0, tol=tol)
    assert fewer.h_star > m.h_star                           # less jump room → a larger step
    assert max_step(Relation(paper_problem, paper_cert, RMAX), 0.0, lo=2.0, hi=3.0).h_star is None
    for kw in ({"lo": 0.0}, {"lo": 1.0, "hi": 0.5}, {"tol": 0.0}):
        with pytest.raises(InputError):
            max_step(Relation(paper_problem, paper_cert, RMAX), 0.0, **kw)


# --- validation against the exact ZOH loop, densely between samples -------------------------------

@pytest.mark.slow
def test_case_study_1_at_h_star_keeps_epsilon_between_samples():
    sc, problem, cert, rmax = _case1()
    x0, xh0, _ = sc.initial_state()
    v0 = cf.simulation_function(cert, *sc.initial_state())
    m = max_step(Relation(problem, cert, rmax), v0)
    s, V, err = dense_run(problem, cert, sc.controller, x0, xh0, m.h_star, sc.simulation.duration, rmax)
    eps = problem.epsilon
    assert V.size > 8 * s.t.size * 0.9                        # really sampled between the samples
    assert V.max() <= m.at_h_star.worst_bound <= eps and err.max() <= eps
    assert len(s.jumps) == 3                                  # and all within the certified jump class
    assert in_sampled_class(cert, eps, rmax, v0, s.jumps, DEFAULT_JUMP_FRACTION)
    assert not in_sampled_class(cert, eps, rmax, v0, s.jumps, 0.3)   # (the rule can fail: the last uses 0.41)


def test_bad_case_at_h_star_stays_within_the_bound(paper_problem, paper_cert):
    f = DEFAULT_JUMP_FRACTION
    m = max_step(Relation(paper_problem, paper_cert, RMAX), 0.0, f)
    ctl, x0, xh0 = bad_case(paper_problem, paper_cert, RMAX, m.h_star, f)
    s, V, err = dense_run(paper_problem, paper_cert, ctl, x0, xh0, m.h_star, 40.0, RMAX, per_step=16)
    (j,) = s.jumps
    assert j.size == pytest.approx(f * (paper_problem.epsilon - j.omega), rel=1e-2)     # (almost) all of its room
    assert in_sampled_class(paper_cert, paper_problem.epsilon, RMAX, 0.0, s.jumps, f)
    assert s.summary()["rbar_violations"] == 0 and s.summary()["max_rbar"] == pytest.approx(RMAX, rel=1e-9)
    assert V.max() <= m.at_h_star.worst_bound <= paper_problem.epsilon and err.max() <= paper_problem.epsilon


def test_bad_case_breaks_epsilon_once_the_held_loop_is_unstable(paper_problem, paper_cert):
    """The bound is conservative (docs/sampled_data.md §8): the bad case keeps ε until the ZOH loop itself loses
    stability, which is found here from the eigenvalues of Φ(h) + Γ(h)K alone."""
    A, B, K = paper_problem.concrete.A, paper_problem.concrete.B, paper_cert.K

    def radius(h: float) -> float:
        Phi, Gam = zoh(A, B, h)
        return float(max(abs(np.linalg.eigvals(Phi + Gam @ K))))

    lo, hi = 0.5, 3.0                                                 # radius(lo) < 1 < radius(hi)
    assert radius(lo) < 1 < radius(hi)
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if radius(mid) < 1 else (lo, mid)
    h_unstable = lo
    f = DEFAULT_JUMP_FRACTION
    h_star = max_step(Relation(paper_problem, paper_cert, RMAX), 0.0, f).h_star
    assert h_star < h_unstable
    for h, keeps in ((0.95 * h_unstable, True), (1.05 * h_unstable, False)):
        ctl, x0, xh0 = bad_case(paper_problem, paper_cert, RMAX, h, f, t_jump=150.0, duration=200.0)
        _, V, err = dense_run(paper_problem, paper_cert, ctl, x0, xh0, h, 200.0, RMAX)
        assert (V.max() <= paper_problem.epsilon and err.max() <= paper_problem.epsilon) == keeps
        assert not sampled_certificate(Relation(paper_problem, paper_cert, RMAX), h, 0.0, f).holds
