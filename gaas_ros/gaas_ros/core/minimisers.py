"""The paper's convex minimisations over Q, R, S for a given M (cvxpy; loaded only when one is needed)."""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InfeasibleError
from .sdp import solve_problem
from .systems import Problem


def minimal_rbar1(problem: Problem, cert: Certificate) -> float:
    """min_Q ‖M^{1/2}(AP − PÂ + BQ)‖ (eq. linear bounded var1)."""
    c, a = problem.concrete, problem.abstract
    Q = cp.Variable((c.m, a.n))
    Mh = cf.sqrtm_psd(cert.M)
    prob = cp.Problem(cp.Minimize(cp.sigma_max(Mh @ (c.A @ cert.P - cert.P @ a.A + c.B @ Q))))
    solve_problem(prob)
    return float(prob.value)


def minimal_rbar2(problem: Problem, cert: Certificate) -> float:
    """min_{R, S: CS = 0} ‖M^{1/2}(AS + BR − PB̂)‖ (eq. linear bounded var2 with Assumption 4.1's CS = 0)."""
    c, a = problem.concrete, problem.abstract
    R = cp.Variable((c.m, a.m))
    S = cp.Variable((c.n, a.m))
    Mh = cf.sqrtm_psd(cert.M)
    prob = cp.Problem(cp.Minimize(cp.sigma_max(Mh @ (c.A @ S + c.B @ R - cert.P @ a.B))), [c.C @ S == 0])
    solve_problem(prob)
    return float(prob.value)


def minimal_baseline_R(problem: Problem, cert: Certificate) -> tuple[np.ndarray, float]:
    """Girard & Pappas 2009 with S = 0: R = argmin ‖M^{1/2}(BR − PB̂)‖; returns (R, the minimum)."""
    c, a = problem.concrete, problem.abstract
    R = cp.Variable((c.m, a.m))
    Mh = cf.sqrtm_psd(cert.M)
    prob = cp.Problem(cp.Minimize(cp.sigma_max(Mh @ (c.B @ R - cert.P @ a.B))))
    status = solve_problem(prob)
    if R.value is None:
        raise InfeasibleError(f"baseline R: the minimisation of ‖M^{{1/2}}(BR − PB̂)‖ failed ({status})")
    return np.asarray(R.value), float(prob.value)
