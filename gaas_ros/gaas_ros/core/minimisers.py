"""The paper's minimisations over Q, R, S for a given M, each min_X ‖M^{1/2}(G X − T)‖ (spectral norm).

With one column (a one-dimensional abstract state for Q, abstract input for R, S) the spectral norm of
the residual is its 2-norm, so the minimisation is a least-squares problem in the M-norm, solved exactly
by numpy. With several columns it is a convex problem for cvxpy, which is imported only then.
"""

from __future__ import annotations

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InfeasibleError
from .linalg import null_space
from .systems import Problem


def least_spectral(M: np.ndarray, G: np.ndarray, T: np.ndarray, what: str) -> tuple[np.ndarray, float]:
    """argmin_X ‖M^{1/2}(G X − T)‖ and the norm it reaches (exact for one column, else cvxpy)."""
    Mh = cf.sqrtm_psd(M)
    if T.shape[1] == 1:
        X = np.linalg.lstsq(Mh @ G, Mh @ T, rcond=None)[0]
    else:
        import cvxpy as cp

        from .sdp import solve_problem

        var = cp.Variable((G.shape[1], T.shape[1]))
        status = solve_problem(cp.Problem(cp.Minimize(cp.sigma_max(Mh @ (G @ var - T)))))
        if var.value is None:
            raise InfeasibleError(f"{what}: the minimisation of ‖M^{{1/2}}(·)‖ failed ({status})")
        X = np.asarray(var.value)
    return X, float(np.linalg.norm(Mh @ (G @ X - T), 2))


def minimal_q(problem: Problem, cert: Certificate) -> tuple[np.ndarray, float]:
    """argmin_Q ‖M^{1/2}(AP − PÂ + BQ)‖ and the minimum (eq. linear QRS select 1)."""
    c, a = problem.concrete, problem.abstract
    return least_spectral(cert.M, c.B, cert.P @ a.A - c.A @ cert.P, "r̄1's Q")


def minimal_rbar1(problem: Problem, cert: Certificate) -> float:
    """min_Q ‖M^{1/2}(AP − PÂ + BQ)‖ (eq. linear bounded var1)."""
    return minimal_q(problem, cert)[1]


def minimal_rbar2(problem: Problem, cert: Certificate) -> float:
    """min_{R, S: CS = 0} ‖M^{1/2}(AS + BR − PB̂)‖ (eq. linear bounded var2 with Assumption 4.1's CS = 0).

    S = N s with N a basis of ker C, so the minimisation is over (s, R) without a constraint."""
    c, a = problem.concrete, problem.abstract
    N = null_space(c.C) if c.p else np.eye(c.n)
    return least_spectral(cert.M, np.hstack([c.A @ N, c.B]), cert.P @ a.B, "r̄2's R, S")[1]


def minimal_baseline_R(problem: Problem, cert: Certificate) -> tuple[np.ndarray, float]:
    """Girard & Pappas 2009 with S = 0: R = argmin ‖M^{1/2}(BR − PB̂)‖; returns (R, the minimum)."""
    return least_spectral(cert.M, problem.concrete.B, cert.P @ problem.abstract.B, "baseline R")
