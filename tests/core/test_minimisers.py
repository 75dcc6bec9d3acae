"""The paper's minimisations over Q, R, S (core/minimisers.py): with one column, least squares in the M-norm
reaches the optimum of the spectral-norm problem as cvxpy solves it; with several columns cvxpy is used."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest
from paths import CONFIG

from gaas_ros.core import certificate as cf
from gaas_ros.core.baseline import baseline_certificate
from gaas_ros.core.minimisers import least_spectral, minimal_baseline_R, minimal_rbar1, minimal_rbar2
from gaas_ros.core.scenario import load_scenario


def _solver_minimum(M, G, T, constraints=lambda X: []) -> float:
    """The reference: min_X σmax(M^{1/2}(G X − T)) by cvxpy (Clarabel)."""
    X = cp.Variable((G.shape[1], T.shape[1]))
    prob = cp.Problem(cp.Minimize(cp.sigma_max(cf.sqrtm_psd(M) @ (G @ X - T))), constraints(X))
    prob.solve(solver="CLARABEL")
    return float(prob.value)


ONE_INPUT = ["case_study_1.yaml", "case_study_2.yaml", "examples/triple_integrator.yaml", "examples/two_mass.yaml",
             "examples/zero_at_zero.yaml"]


@pytest.mark.parametrize("name", ONE_INPUT)
def test_one_column_least_squares_is_the_spectral_optimum(name: str) -> None:
    relation = load_scenario(CONFIG / name).resolve().relation
    problem, cert = relation.problem, relation.cert
    c, a = problem.concrete, problem.abstract
    assert a.m == 1
    R, value = minimal_baseline_R(problem, cert)
    assert value == pytest.approx(_solver_minimum(cert.M, c.B, cert.P @ a.B), rel=1e-5, abs=1e-8)
    # optimal: the residual is M-orthogonal to the range of B (the normal equations)
    Mh = cf.sqrtm_psd(cert.M)
    r = Mh @ (c.B @ R - cert.P @ a.B)
    assert np.abs((Mh @ c.B).T @ r).max() <= 1e-9 * max(1.0, np.abs(Mh @ c.B).max() * np.abs(r).max())
    S2 = cp.Variable((c.n, a.m))
    R2 = cp.Variable((c.m, a.m))
    ref2 = cp.Problem(cp.Minimize(cp.sigma_max(Mh @ (c.A @ S2 + c.B @ R2 - cert.P @ a.B))), [c.C @ S2 == 0])
    ref2.solve(solver="CLARABEL")
    assert minimal_rbar2(problem, cert) == pytest.approx(ref2.value, rel=1e-5, abs=1e-8)
    if a.n == 1:
        assert minimal_rbar1(problem, cert) == pytest.approx(
            _solver_minimum(cert.M, c.B, cert.P @ a.A - c.A @ cert.P), rel=1e-5, abs=1e-8)
    base = baseline_certificate(problem, cert)
    assert not base.S.any() and np.array_equal(base.M, cert.M) and np.array_equal(base.K, cert.K)


def test_several_columns_go_to_the_solver() -> None:
    relation = load_scenario(CONFIG / "examples/hill_frame.yaml").resolve().relation
    problem, cert = relation.problem, relation.cert
    c, a = problem.concrete, problem.abstract
    assert a.m > 1
    assert minimal_baseline_R(problem, cert)[1] == pytest.approx(
        _solver_minimum(cert.M, c.B, cert.P @ a.B), rel=1e-5, abs=1e-8)


def test_least_spectral_on_a_random_problem() -> None:
    rng = np.random.default_rng(3)
    L = rng.normal(size=(4, 4))
    M, G = L @ L.T + np.eye(4), rng.normal(size=(4, 2))
    for cols in (1, 3):
        T = rng.normal(size=(4, cols))
        X, value = least_spectral(M, G, T, "test")
        assert X.shape == (2, cols)
        assert value == pytest.approx(_solver_minimum(M, G, T), rel=1e-5)
        assert value == pytest.approx(np.linalg.norm(cf.sqrtm_psd(M) @ (G @ X - T), 2))
