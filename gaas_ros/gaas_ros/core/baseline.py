"""The Girard & Pappas 2009 refinement: the special case S = 0 of the gAAS interface.

V = sqrt((x − P x̂)ᵀ M (x − P x̂)), u = K(x − P x̂) + Q x̂ + R û with R = argmin ‖M^{1/2}(BR − PB̂)‖.
With S = 0, r̄3 = 0 and the drift r̄2‖û‖ must fit the budget on its own: its guarantee is
2 (r̄1 ‖x̂‖max + r̄2 ‖û‖max) / a1 ≤ ε (Thm 4.2 (i) with S = 0).
"""

from __future__ import annotations

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .minimisers import minimal_baseline_R
from .systems import Problem


def baseline_certificate(problem: Problem, cert: Certificate) -> Certificate:
    """Same M, K, a1, P, Q as `cert`; S = 0 and R = argmin ‖M^{1/2}(BR − PB̂)‖."""
    R, _ = minimal_baseline_R(problem, cert)
    B, PB = problem.concrete.B, cert.P @ problem.abstract.B
    if np.allclose(B @ R, PB, atol=1e-9):        # BR = PB̂ solvable: its exact least-norm solution
        R = np.linalg.lstsq(B, PB, rcond=None)[0]
    return cert.baseline(R)


def baseline_rbar_max(problem: Problem, cert_b: Certificate) -> float:
    """r̄1 ‖x̂‖max + r̄2 ‖û‖max (+ r̄_w w̄ under a declared disturbance, docs/robustness.md): the drift the
    baseline must absorb (inf if a needed bound is missing)."""
    drift = cf.domain_drift(cf.rbar1(problem, cert_b), cf.rbar2(problem, cert_b), problem.xhat_max, problem.uhat_max)
    return drift + cf.disturbance_drift(problem, cert_b)


def baseline_epsilon(problem: Problem, cert_b: Certificate) -> float:
    """The smallest ε the baseline's bound certifies: 2 r̄max / a1."""
    return cf.drift_level(baseline_rbar_max(problem, cert_b), cert_b.a1)
