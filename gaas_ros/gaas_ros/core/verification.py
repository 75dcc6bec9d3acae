"""`verify`: every condition of Assumption 4.1 and Thm 4.2 as a named, measured check, plus all bounds."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InputError
from .minimisers import minimal_rbar1, minimal_rbar2
from .systems import Problem

INPUT_FORMS = ("exact", "paper")
STRICT_RTOL = 1e-12     # M ≻ 0: λmin(M) > 1e-12 λmax(M)
LMI_RTOL = 1e-9         # the Lyapunov LMI must hold for some a1' > a1 (1 + 1e-9)


@dataclass(frozen=True)
class Check:
    name: str
    source: str          # the paper's equation or condition
    passed: bool
    value: float
    tolerance: float
    detail: str
    in_verdict: bool = True


@dataclass(frozen=True)
class Bounds:
    rbar1: float
    rbar2: float
    rbar3: float
    rbar_max: float
    rbar_max_source: str           # "given" or "full budget a1·ε/2"
    drift_level: float             # 2 r̄max / a1
    jump_room: float               # ε − 2 r̄max / a1: what the budget leaves for jumps
    rate_bound: float              # admissible ‖dû/dt‖ under r̄max
    rate_bound_full_budget: float  # admissible ‖dû/dt‖ with r̄max = a1 ε / 2
    jump_norm_allowance: float     # ‖δ‖ ≤ (ε − 2r̄max/a1)/r̄3, once V_g has settled at the drift level
    largest_a1: float
    input_bound_paper: float
    input_bound_exact: float
    input_form: str                # which of the two the verdict used
    initial_value: float | None    # V_g(x0, x̂0, û0)
    jump_norm_allowance_at_t0: float | None  # (ε − ω(t0))/r̄3

    def admissible_jump(self, tau: float, t0: float, epsilon: float, a1: float) -> float:
        """Cor. 4.3 for a first jump at τ: the ‖M^{1/2}Sδ‖ allowed is ε − ω(τ)."""
        if self.initial_value is None:
            raise InputError("admissible_jump: the scenario gives no initial state, so ω(τ) is unknown")
        return epsilon - cf.decay_bound(tau, t0, self.initial_value, a1, self.rbar_max)


@dataclass
class Verification:
    checks: list[Check]
    bounds: Bounds
    notes: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks if c.in_verdict)

    def failures(self) -> str:
        """The failed checks of the verdict on one line: 'M ≻ 0 (Assumption 4.1): λmin(M) = -1; …'."""
        return "; ".join(f"{c.name} ({c.source}): {c.detail}" for c in self.checks if c.in_verdict and not c.passed)

    def check(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def to_dict(self) -> dict[str, object]:
        return {"passed": self.passed, "checks": [asdict(c) for c in self.checks],
                "bounds": asdict(self.bounds), "notes": list(self.notes)}


def verify(problem: Problem, cert: Certificate, rbar_max: float | None = None, input_form: str = "exact",
           initial: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None, tol: float = 1e-7) -> Verification:
    """Check (M, K, a1, P, Q, R, S) against Assumption 4.1 and Thm 4.2 in plain numpy."""
    if input_form not in INPUT_FORMS:
        raise InputError(f"input_form: expected one of {INPUT_FORMS}, got {input_form!r}")
    cert = Certificate.build(problem, cert.M, cert.K, cert.a1, cert.P, cert.Q, cert.R, cert.S)
    c, a, eps, b = problem.concrete, problem.abstract, problem.epsilon, problem.input_bound
    checks: list[Check] = []

    def scale(*arrays: np.ndarray) -> float:
        return tol * max([1.0] + [float(np.abs(x).max()) for x in arrays if x.size])

    def equal(name: str, source: str, lhs: np.ndarray, rhs: np.ndarray) -> None:
        err = float(np.abs(lhs - rhs).max()) if lhs.size else 0.0
        t = scale(lhs, rhs)
        checks.append(Check(name, source, err <= t, err, t, f"max |difference| = {err:.3g}"))

    equal("CP = Ĉ", "Assumption 4.1", c.C @ cert.P, a.C)
    equal("CS = 0", "Assumption 4.1", c.C @ cert.S, np.zeros((c.p, a.m)))
    equal("M = Mᵀ", "Assumption 4.1", cert.M, cert.M.T)
    M = (cert.M + cert.M.T) / 2
    # Strict inequalities are scale-free: M ≻ 0 needs cond(M) < 1e12, the LMI needs a1 below the
    # largest decay rate of (M, K) by a relative 1e-9 (beyond the rounding of the eigenvalues).
    eig = np.linalg.eigvalsh(M)
    lam_min, lam_max = float(eig.min()), float(eig.max())
    strict = STRICT_RTOL * max(abs(lam_max), 1e-300)
    checks.append(Check("M ≻ 0", "Assumption 4.1", lam_min > strict, lam_min, strict, f"λmin(M) = {lam_min:.6g}"))
    t = scale(M)
    cc = float(np.linalg.eigvalsh(M - c.C.T @ c.C).min())
    checks.append(Check("CᵀC ⪯ M", "Assumption 4.1", cc >= -t, cc, t, f"λmin(M − CᵀC) = {cc:.6g}"))
    lyap = float(np.linalg.eigvalsh(cf.lyapunov_matrix(c, cert)).max())
    a1_max = cf.largest_decay_rate(c, M, cert.K) if lam_min > 0 else -np.inf
    margin = LMI_RTOL * cert.a1
    checks.append(Check("(A+BK)ᵀM + M(A+BK) ≺ −a1 M", "eq. (linear Lyapunov ineq)",
                        bool(lyap < 0 and a1_max - cert.a1 > margin), lyap, margin,
                        f"worst eigenvalue {lyap:.6g} at a1 = {cert.a1:g}; holds for every a1 < {a1_max:.6g}"))

    r1, r2, r3 = cf.rbar1(problem, cert), cf.rbar2(problem, cert), cf.rbar3(cert)
    checks.extend(_argmin_checks(problem, cert, r1, r2, tol))

    full = cf.drift_budget(cert.a1, eps)
    source = "given" if rbar_max is not None else "full budget a1·ε/2"
    rmax = full if rbar_max is None else _nonneg(rbar_max)
    drift = cf.drift_level(rmax, cert.a1)
    checks.append(Check("2 r̄max / a1 ≤ ε", "Thm 4.2 (i)", drift <= eps * (1 + tol), drift, eps * tol,
                        f"2·{rmax:.6g}/{cert.a1:g} = {drift:.6g} against ε = {eps:g}"))
    rate = cf.rate_bound(r1, r2, r3, rmax, problem.xhat_max, problem.uhat_max)
    rate_full = cf.rate_bound(r1, r2, r3, full, problem.xhat_max, problem.uhat_max)
    room = rmax - cf.domain_drift(r1, r2, problem.xhat_max, problem.uhat_max)
    checks.append(Check("r̄1‖x̂‖ + r̄2‖û‖ ≤ r̄max", "Thm 4.2 (i)", room >= 0, room, 0.0,
                        f"r̄max − r̄1‖x̂‖max − r̄2‖û‖max = {room:.6g} left for r̄3‖dû/dt‖" if room >= 0 else
                        "r̄1‖x̂‖ + r̄2‖û‖ may exceed r̄max on the abstract domain (or a domain bound is missing)"))

    paper = cf.input_bound_paper(cert, eps, problem.xhat_max, problem.uhat_max)
    exact = cf.input_bound_exact(cert, eps, problem.xhat_max, problem.uhat_max)
    used = exact if input_form == "exact" else paper
    label = ("exact: ε√λmax(K M⁻¹ Kᵀ) + ‖Q‖‖x̂‖max + ‖R‖‖û‖max" if input_form == "exact"
             else "paper: ‖K‖ε/√λmin(M) + ‖Q‖‖x̂‖max + ‖R‖‖û‖max")
    checks.append(Check("‖u‖ ≤ b", "eq. (input constraint)", used <= b * (1 + tol), used, b * tol,
                        f"{label} = {used:.6g} against b = {b:g} (paper bound {paper:.6g}, exact {exact:.6g})"))

    v0 = allowance0 = None
    if initial is not None:
        v0 = cf.simulation_function(cert, *initial)
        checks.append(Check("V_g(x0, x̂0, û0) ≤ ε", "Thm 4.2 (iii)", v0 <= eps, v0, 0.0,
                            f"V_g at t0 = {v0:.6g}"))
        allowance0 = cf.jump_norm_allowance(v0, eps, r3)
    bounds = Bounds(r1, r2, r3, rmax, source, drift, eps - drift, rate, rate_full,
                    cf.jump_norm_allowance(drift, eps, r3), a1_max, paper, exact, input_form, v0, allowance0)
    return Verification(checks, bounds)


def _nonneg(value: float) -> float:
    if not np.isfinite(value) or value < 0:
        raise InputError(f"budget.rbar_max: expected a finite non-negative number, got {value}")
    return float(value)


def _argmin_checks(problem: Problem, cert: Certificate, r1: float, r2: float, tol: float) -> list[Check]:
    """Whether Q and (R, S) are the minimisers the paper selects (eqs. linear QRS select 1 and 2).

    Informational: the proof of Thm 4.2 needs only r̄1, r̄2 evaluated at the chosen Q, R, S.
    """
    out = []
    for name, source, value, best in (
        ("Q minimises ‖M^{1/2}(AP − PÂ + BQ)‖", "eq. (linear QRS select 1)", r1,
         (lambda: minimal_rbar1(problem, cert)) if r1 > tol else (lambda: 0.0)),
        ("R, S minimise ‖M^{1/2}(AS + BR − PB̂)‖", "eq. (linear QRS select 2)", r2,
         (lambda: minimal_rbar2(problem, cert)) if r2 > tol else (lambda: 0.0)),
    ):
        m = best()
        gap = value - m
        t = tol * max(1.0, value)
        out.append(Check(name, source, gap <= max(t, 1e-6 * max(1.0, value)), gap, t,
                         f"value {value:.6g}, minimum {m:.6g}", in_verdict=False))
    return out
