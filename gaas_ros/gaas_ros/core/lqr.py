"""A certificate seeded by LQR, for when the SDP fails at every a1 of the search.

A weakly controllable mode (controllability matrix σmin/σmax ≈ 1 %) can make Clarabel stop with a
numerical error and SCS report "inaccurate" at every a1, although the conditions are easily met. Here
K is the LQR gain for the weights (CᵀC + δI, ρI) and M = s·X with X the Riccati solution, so that
  (A+BK)ᵀX + X(A+BK) = −(CᵀC + δI + ρKᵀK) ≺ 0   a Lyapunov pair; a1 its largest decay rate
                                                 (eq. linear Lyapunov ineq)
  s = the least scale with CᵀC ⪯ sX and ε√λmax(K (sX)⁻¹ Kᵀ) ≤ β     (CᵀC ⪯ M; eq. input constraint)
over a log grid of ρ; P, Q, R, S are the selection's particular solutions. Every candidate goes through
`verify`, like an SDP optimum; the best by the synthesis objective is returned. No optimality claim:
where the SDP solves, its optimum is as good up to its a1 resolution, and it also optimises over the
free part of S.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from . import certificate as cf
from .certificate import Certificate
from .relation import Relation
from .selection import Selection
from .systems import Problem
from .verification import Verification, verify

RHOS = np.geomspace(1e-4, 1e4, 33)      # input weights tried


def lqr_certificates(problem: Problem, sel: Selection, beta: float, drift_fraction: float, rate: float | None,
                     a1_range: tuple[float, float], disturbance_at: float | None = None
                     ) -> list[tuple[float, Certificate, Problem, Verification]]:
    """(ρ, certificate, problem with its ε, verification) for every ρ whose certificate verifies; ε is the
    problem's, or for a given `rate` (min_epsilon) the least ε whose drift budget covers it. With
    `disturbance_at` (max_disturbance: that rate) the problem carries the largest w̄ the certificate tolerates
    at that rate (docs/robustness.md), and a candidate tolerating none is skipped. a1 is the pair's decay
    rate capped at the search's upper end; a pair slower than its lower end is skipped."""
    c = problem.concrete
    CtC = c.C.T @ c.C
    weight = CtC + 1e-6 * (1.0 + np.linalg.norm(CtC, 2)) * np.eye(c.n)
    found = []
    for rho in RHOS:
        try:
            X = sla.solve_continuous_are(c.A, c.B, weight, rho * np.eye(c.m))
        except (np.linalg.LinAlgError, ValueError):
            continue
        X = (X + X.T) / 2
        K = -(c.B.T @ X) / rho
        if not np.all(np.isfinite(X)) or np.linalg.eigvalsh(X).min() <= 0:
            continue
        a1 = min((1 - 1e-6) * cf.largest_decay_rate(c, X, K), a1_range[1])
        if not a1 >= a1_range[0]:
            continue
        eps = problem.epsilon
        M = cf.scaled_to_bounds(X, K, c.C, eps, beta, at_least=0.0)
        cert = Certificate(M, K, a1, sel.P, sel.Q.base, sel.SR[1].base, sel.SR[0].base)
        if rate is not None:
            eps = cf.least_epsilon(problem, cert, rate, drift_fraction) or eps
        prob = problem.with_epsilon(eps)
        rmax = cf.drift_budget(a1, eps, drift_fraction)
        if disturbance_at is not None:
            w = Relation(prob, cert, rmax).tolerated_disturbance(disturbance_at)
            if not (np.isfinite(w) and w > 0):
                continue
            prob = prob.with_disturbance_bound(w)
        report = verify(prob, cert, rbar_max=rmax, rate=disturbance_at)
        if report.passed and (disturbance_at is None or report.bounds.rate_bound >= disturbance_at):
            found.append((float(rho), cert, prob, report))
    return found
