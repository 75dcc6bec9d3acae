"""The declared disturbance: parsing, its share of the budget in verify, the signals, the residual test."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import quad_vec
from scipy.linalg import expm, sqrtm

from gaas_ros.core import certificate as cf
from gaas_ros.core.disturbance import ResidualTest, Signal, residual_gain
from gaas_ros.core.errors import InputError
from gaas_ros.core.scenario import parse_scenario
from gaas_ros.core.systems import Disturbance
from gaas_ros.core.verification import verify

CASE1 = yaml.safe_load((Path(__file__).parents[2] / "gaas_ros/config/case_study_1.yaml").read_text())
BUDGET = "r̄1‖x̂‖ + r̄2‖û‖ + r̄_w w̄ ≤ r̄max"


def scenario(disturbance: dict | None):
    data = copy.deepcopy(CASE1)
    if disturbance is not None:
        data["disturbance"] = disturbance
    return parse_scenario(data, "case_study_1.yaml")


def verified(disturbance: dict | None, rate: float | None = None):
    relation = scenario(disturbance).resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    return problem, cert, verify(problem, cert, rbar_max=rmax, rate=rate)


@pytest.mark.parametrize("key, value, where", [
    ("bound", -1.0, "disturbance.bound"),
    ("bound", "x", "disturbance.bound"),
    ("E", [[1.0, 0.0]], "disturbance.E"),
    ("noise", -0.1, "disturbance.noise"),
    ("colour", 1, "disturbance.colour"),
    ("signal", {"type": "chirp"}, "disturbance.signal.type"),
    ("signal", {"type": "constant", "value": [1.0]}, "disturbance.signal.value"),
    ("signal", {"type": "random", "seed": 1}, "disturbance.signal.period"),
])
def test_a_bad_disturbance_is_refused_naming_its_key(key, value, where):
    spec = {"bound": 0.01, key: value}
    with pytest.raises(InputError, match=where.replace(".", r"\.")):
        scenario(spec)


def test_without_the_key_verify_is_as_before_and_a_zero_bound_changes_no_figure():
    _, _, plain = verified(None)
    _, _, zero = verified({"bound": 0.0})
    assert BUDGET not in [c.name for c in plain.checks]
    assert plain.bounds.rbar_w == 0 and plain.bounds.w_bar == 0
    assert zero.bounds.rate_bound == plain.bounds.rate_bound
    assert zero.bounds.jump_room == plain.bounds.jump_room
    assert zero.check(BUDGET).passed


def test_the_disturbance_takes_its_share_of_the_drift_budget():
    _, cert, plain = verified(None)
    w = 0.01
    problem, _, rep = verified({"bound": w}, rate=plain.bounds.rate_bound / 2)
    b = rep.bounds
    M_half = np.real(sqrtm(cert.M))
    assert b.rbar_w == pytest.approx(np.linalg.norm(M_half, 2), rel=1e-12)     # E = I
    assert b.disturbance_drift == pytest.approx(b.rbar_w * w, rel=1e-12)
    # r̄3 ρ + r̄_w w̄ ≤ r̄max: the rate left is what r̄_w w̄ did not take (case study 1: r̄1 = r̄2 = 0)
    assert b.rate_bound == pytest.approx((b.rbar_max - b.disturbance_drift) / b.rbar3, rel=1e-12)
    assert b.rate_bound < plain.bounds.rate_bound
    assert b.w_bar_max_held == pytest.approx(b.rbar_max / b.rbar_w, rel=1e-12)
    assert b.w_bar_max_at_rate == pytest.approx(b.rbar_max / 2 / b.rbar_w, rel=1e-12)
    assert rep.passed and rep.check(BUDGET).passed
    # beyond what the certificate tolerates with û held, the budget check fails and so does the verdict
    _, _, over = verified({"bound": 1.01 * b.w_bar_max_held})
    assert not over.check(BUDGET).passed and not over.passed
    assert "r̄_w w̄" in over.check(BUDGET).detail


def test_least_epsilon_grows_with_the_disturbance():
    problem, cert, _ = verified({"bound": 0.01})
    plain, *_ = verified(None)
    assert cf.least_epsilon(problem, cert, 0.01, 1.0) > cf.least_epsilon(plain, cert, 0.01, 1.0)


def test_residual_gain_bounds_the_integral_tightly():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(3, 3)) - 0.5 * np.eye(3)
    E = rng.normal(size=(3, 2))
    L = rng.normal(size=(3, 3))
    M = L @ L.T + 0.1 * np.eye(3)
    Mh = np.real(sqrtm(M))
    for h in (1e-3, 0.1, 1.0):
        exact = quad_vec(lambda s: np.linalg.norm(Mh @ expm(A * s) @ E, 2), 0, h, epsabs=1e-14, epsrel=1e-12)[0]
        beta = residual_gain(M, A, E, h)
        assert exact <= beta <= exact * 1.1


def test_the_residual_test_holds_inside_the_bound_and_proves_a_violation_beyond_it():
    problem, cert, _ = verified({"bound": 0.01})
    c, d, h = problem.concrete, problem.disturbance, 0.01
    test = ResidualTest.build(c.A, c.B, cert.M, d, h)
    x0, u = np.array([0.3, -0.2]), np.array([0.1])
    # the direction that the step amplifies most in the M-norm, at ‖w‖ = w̄ and at 2 w̄
    G = test.Mh @ sum(expm(c.A * s) for s in np.linspace(0, h, 2001)[:-1]) * (h / 2000) @ d.E
    direction = np.linalg.svd(G)[2][0]
    for scale, exceeded in ((0.999, False), (2.0, True)):
        w = scale * d.bound * direction
        x1 = expm(c.A * h) @ x0 + _zoh_input(c.A, np.hstack([c.B, d.E]), h) @ np.concatenate([u, w])
        r = test.residual(x0, u, x1)
        assert test.exceeded(r) is exceeded
        assert test.mismatch(r) == pytest.approx(r / test.beta, rel=1e-12)
        assert (test.mismatch(r) <= d.bound) is not exceeded


def test_measurement_noise_widens_the_residual_bound():
    problem, cert, _ = verified({"bound": 0.01, "noise": 1e-4})
    c, d = problem.concrete, problem.disturbance
    test = ResidualTest.build(c.A, c.B, cert.M, d, 0.01)
    Mh = np.real(sqrtm(cert.M))
    assert test.noise_term == pytest.approx(1e-4 * (np.linalg.norm(Mh, 2) + np.linalg.norm(Mh @ test.Phi, 2)))
    assert test.bound == pytest.approx(test.beta * d.bound + test.noise_term)
    assert test.mismatch(test.noise_term) == 0.0


def test_signals():
    d = Disturbance(np.eye(2), 0.5).checked(2)
    M = np.diag([1.0, 4.0])
    e = np.array([1.0, 1.0])
    worst = Signal("worst_case", scale=2.0).at(0.0, d, M, e)
    assert np.linalg.norm(worst) == pytest.approx(1.0)
    assert np.allclose(worst / np.linalg.norm(worst), M @ e / np.linalg.norm(M @ e))
    assert not np.any(Signal("worst_case").at(0.0, d, M, np.zeros(2)))
    rnd = Signal("random", seed=7, period=0.1)
    values = [rnd.at(t, d) for t in np.linspace(0, 1, 101)]
    assert max(np.linalg.norm(v) for v in values) <= 0.5
    assert np.array_equal(rnd.at(0.21, d), rnd.at(0.29, d)) and not np.array_equal(rnd.at(0.29, d), rnd.at(0.31, d))
    assert np.array_equal(rnd.at(0.25, d), Signal("random", seed=7, period=0.1).at(0.25, d))
    assert rnd.breaks(0.05, 0.32) == pytest.approx([0.1, 0.2, 0.3])
    sine = Signal("sinusoid", amplitude=np.array([0.3, 0.0]), frequency=2.0)
    assert sine.at(0.125, d) == pytest.approx([0.3, 0.0])


def _zoh_input(A: np.ndarray, B: np.ndarray, h: float) -> np.ndarray:
    n, m = B.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B
    return expm(big * h)[:n, n:]


def test_the_baseline_absorbs_the_disturbance_too():
    from gaas_ros.core.baseline import baseline_certificate, baseline_epsilon

    problem, cert, _ = verified({"bound": 0.01})
    plain, *_ = verified(None)
    cert_b = baseline_certificate(problem, cert)
    grows = cf.drift_level(cf.rbar_w(problem, cert_b) * 0.01, cert_b.a1)
    assert baseline_epsilon(problem, cert_b) == pytest.approx(baseline_epsilon(plain, cert_b) + grows, rel=1e-12)


def test_rounding_alone_never_proves_a_mismatch():
    problem, cert, _ = verified({"bound": 0.0})
    c, h = problem.concrete, 0.1
    test = ResidualTest.build(c.A, c.B, cert.M, problem.disturbance, h)
    x0, u = np.array([40.0, -0.3]), np.array([0.2])
    half = ResidualTest.build(c.A, c.B, cert.M, problem.disturbance, h / 2)
    x1 = half.Phi @ (half.Phi @ x0 + half.Gamma @ u) + half.Gamma @ u      # the same step as two halves, w = 0
    r = test.residual(x0, u, x1)
    rounding = test.rounding(x1, test.Phi @ x0, test.Gamma @ u)
    assert not test.exceeded(r, rounding)
    assert test.exceeded(r + 10 * rounding, rounding)
