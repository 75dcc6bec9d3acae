"""`verify`: every condition of Assumption 4.1 and Thm 4.2 as a named, measured check, plus all bounds."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InputError
from .minimisers import minimal_q, minimal_rbar1, minimal_rbar2
from .relation import Relation
from .systems import Problem

INPUT_FORMS = ("exact", "paper")
ETA_MAX = 1e-6          # PASS needs the proven ‖y − ŷ‖ ≤ ε(1 + η) with η ≤ ETA_MAX (docs/verification.md)
ROUNDING_SHARE = 0.1    # the checks' own rounding (Metric.rounding) may take at most this share of ETA_MAX
LMI_RTOL = 1e-9         # the Lyapunov LMI must hold for some a1' > a1 (1 + 1e-9), beyond its rounding
COND_MAX_PER_N = ROUNDING_SHARE * ETA_MAX / (8 * float(np.finfo(float).eps))   # κ(DMD) ≤ this / n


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
    eta: float = 0.0               # proven: ‖y − ŷ‖ ≤ ε(1 + η) (check "‖y − ŷ‖ ≤ ε(1 + η)")
    condition: float = 1.0         # κ = cond(D M D), D = diag(M)^{-1/2}
    rbar_w: float = 0.0            # ‖M^{1/2} E‖ (docs/robustness.md); 0 without a disturbance
    w_bar: float = 0.0             # the declared bound on ‖w‖
    disturbance_drift: float = 0.0  # r̄_w w̄, its share of r̄max
    w_bar_max_held: float = math.inf     # the largest w̄ tolerated with û held constant (dû/dt = 0)
    w_bar_max_at_rate: float | None = None   # ... at the scenario's rate (`rate` of verify), if given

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
           initial: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None, tol: float = 1e-7,
           rate: float | None = None) -> Verification:
    """Check (M, K, a1, P, Q, R, S) against Assumption 4.1 and Thm 4.2 in plain numpy; with a declared
    disturbance, against its budget too (docs/robustness.md). `rate`: the ‖dû/dt‖ the scenario's abstract
    controller keeps to, for the largest w̄ at that rate."""
    if input_form not in INPUT_FORMS:
        raise InputError(f"input_form: expected one of {INPUT_FORMS}, got {input_form!r}")
    cert = Certificate.build(problem, cert.M, cert.K, cert.a1, cert.P, cert.Q, cert.R, cert.S)
    c, a, eps, b = problem.concrete, problem.abstract, problem.epsilon, problem.input_bound
    checks: list[Check] = []

    asym = _asymmetry(cert.M)
    checks.append(Check("M = Mᵀ", "Assumption 4.1", asym <= tol, asym, tol,
                        f"max |M_ij − M_ji| / √(M_ii M_jj) = {asym:.3g}"))
    M = (cert.M + cert.M.T) / 2
    metric = cf.Metric.of(M)
    cond_max = COND_MAX_PER_N / c.n
    checks.append(_definite(M, metric, cond_max))
    rounding = metric.rounding if metric is not None else np.inf
    # ‖y − ŷ‖ = ‖C e + (CP − Ĉ) x̂ + CS û‖ ≤ √λmax(C M⁻¹ Cᵀ) V_g + ‖CP − Ĉ‖‖x̂‖ + ‖CS‖‖û‖ (proof of Thm 4.2)
    gain = math.sqrt(metric.inverse_gain(c.C)) if metric is not None else np.inf
    eta_c = gain - 1.0
    checks.append(Check("CᵀC ⪯ M", "Assumption 4.1", eta_c <= ETA_MAX, eta_c, ETA_MAX,
                        f"‖C e‖ ≤ {gain:.9g}·V_g: λmax(M^-½ CᵀC M^-½) = {gain ** 2:.9g}" if metric is not None else
                        "M is not positive definite"))
    share_p = _output_share(checks, "CP = Ĉ", c.C @ cert.P - a.C, (c.C, cert.P), problem.xhat_max, "x̂",
                            "xhat_max", eps)
    share_s = _output_share(checks, "CS = 0", c.C @ cert.S, (c.C, cert.S), problem.uhat_max, "û", "uhat_max", eps)

    if metric is not None:
        rates = cf.decay_rates(c, M, cert.K)
        a1_max = float(rates.min())
        margin = max(LMI_RTOL * cert.a1, rounding * float(np.abs(rates).max()))
    else:
        a1_max, margin = -np.inf, LMI_RTOL * cert.a1
    checks.append(Check("(A+BK)ᵀM + M(A+BK) ≺ −a1 M", "eq. (linear Lyapunov ineq)", a1_max - cert.a1 > margin,
                        cert.a1 - a1_max, margin,
                        f"λmax of ((A+BK)ᵀM + M(A+BK) + a1 M, M) = {cert.a1 - a1_max:.6g} at a1 = {cert.a1:g}; "
                        f"holds for every a1 < {a1_max:.6g}"))

    full = cf.drift_budget(cert.a1, eps)
    source = "given" if rbar_max is not None else "full budget a1·ε/2"
    rel = Relation(problem, cert, full if rbar_max is None else _nonneg(rbar_max))
    rmax, (r1, r2, r3), drift = rel.rbar_max, rel.rbars, rel.drift_level
    checks.extend(_argmin_checks(problem, cert, r1, r2, tol))

    checks.append(Check("2 r̄max / a1 ≤ ε", "Thm 4.2 (i)", drift <= eps * (1 + ETA_MAX), drift, eps * ETA_MAX,
                        f"2·{rmax:.6g}/{cert.a1:g} = {drift:.6g} against ε = {eps:g}"))
    rw, dist = cf.rbar_w(problem, cert), cf.disturbance_drift(problem, cert)
    rate_bound = rel.rate_bound
    rate_full = cf.rate_bound(r1, r2, r3, full - dist, problem.xhat_max, problem.uhat_max)
    room = rmax - cf.domain_drift(r1, r2, problem.xhat_max, problem.uhat_max)
    checks.append(Check("r̄1‖x̂‖ + r̄2‖û‖ ≤ r̄max", "Thm 4.2 (i)", room >= 0, room, 0.0,
                        f"r̄max − r̄1‖x̂‖max − r̄2‖û‖max = {room:.6g} left for r̄3‖dû/dt‖" if room >= 0 else
                        "r̄1‖x̂‖ + r̄2‖û‖ may exceed r̄max on the abstract domain (or a domain bound is missing)"))
    held = cf.largest_disturbance(r1, r2, r3, rw, rmax, 0.0, problem.xhat_max, problem.uhat_max)
    at_rate = (None if rate is None else
               cf.largest_disturbance(r1, r2, r3, rw, rmax, rate, problem.xhat_max, problem.uhat_max))
    if problem.disturbance is not None:
        left = room - dist
        shares = (f"drift r̄1‖x̂‖max + r̄2‖û‖max = {rmax - room:.6g}, disturbance r̄_w w̄ = {rw:.6g}·"
                  f"{problem.w_bar:g} = {dist:.6g}, left for r̄3‖dû/dt‖ {left:.6g} (of r̄max = {rmax:.6g}; "
                  f"jumps: ε − 2r̄max/a1 = {eps - drift:.6g})")
        checks.append(Check("r̄1‖x̂‖ + r̄2‖û‖ + r̄_w w̄ ≤ r̄max", "Thm 4.2 (i) with Ew (docs/robustness.md)",
                            bool(left >= 0), float(left), 0.0, shares + (f"; tolerates w̄ ≤ {held:.6g} with û "
                                                                        "held" if left >= 0 else "")))

    paper = cf.input_bound_paper(cert, eps, problem.xhat_max, problem.uhat_max)
    exact = cf.input_bound_exact(cert, eps, problem.xhat_max, problem.uhat_max)
    used = exact if input_form == "exact" else paper
    label = ("exact: ε√λmax(K M⁻¹ Kᵀ) + ‖Q‖‖x̂‖max + ‖R‖‖û‖max" if input_form == "exact"
             else "paper: ‖K‖ε/√λmin(M) + ‖Q‖‖x̂‖max + ‖R‖‖û‖max")
    checks.append(Check("‖u‖ ≤ b", "eq. (input constraint)", used <= b * (1 + ETA_MAX), used, b * ETA_MAX,
                        f"{label} = {used:.6g} against b = {b:g} (paper bound {paper:.6g}, exact {exact:.6g})"))

    v0 = allowance0 = None
    if initial is not None:
        v0 = cf.simulation_function(cert, *initial)
        checks.append(Check("V_g(x0, x̂0, û0) ≤ ε", "Thm 4.2 (iii)", v0 <= eps, v0, 0.0,
                            f"V_g at t0 = {v0:.6g}"))
        allowance0 = cf.jump_norm_allowance(v0, eps, r3)
    # V_g ≤ max(ε, 2 r̄max/a1) (Thm 4.2), so ‖y − ŷ‖ ≤ ε(1 + η) with η below, rounding included.
    eta = (max(drift / eps, 1.0) * gain - 1.0) + share_p + share_s + rounding
    checks.append(Check("‖y − ŷ‖ ≤ ε(1 + η)", "Thm 4.2 (ii)", bool(eta <= ETA_MAX), float(eta), ETA_MAX,
                        f"proven: ‖y − ŷ‖ ≤ {eps * (1 + eta):.9g} = ε(1 + η), η = {eta:.3g} (CᵀC ⪯ M "
                        f"{eta_c:.3g}, CP = Ĉ {share_p:.3g}, CS = 0 {share_s:.3g}, rounding {rounding:.3g})"))
    bounds = Bounds(r1, r2, r3, rmax, source, drift, eps - drift, rate_bound, rate_full,
                    cf.jump_norm_allowance(drift, eps, r3), a1_max, paper, exact, input_form, v0, allowance0,
                    float(eta), float(metric.cond if metric is not None else np.inf),
                    rw, problem.w_bar, dist, held, at_rate)
    return Verification(checks, bounds)


def _asymmetry(M: np.ndarray) -> float:
    """max |M_ij − M_ji| / √(|M_ii M_jj|), alike however the states are scaled."""
    d = np.sqrt(np.abs(np.diag(M)))
    scale = np.outer(d, d)
    diff = np.abs(M - M.T)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(diff == 0, 0.0, diff / scale)
    return float(rel.max()) if rel.size else 0.0


def _definite(M: np.ndarray, metric: cf.Metric | None, cond_max: float) -> Check:
    """M ≻ 0, and well enough conditioned that the other checks mean what they print (docs/verification.md)."""
    if metric is None:
        lam = float(np.linalg.eigvalsh(M).min()) if np.all(np.isfinite(M)) else np.nan
        return Check("M ≻ 0", "Assumption 4.1", False, np.inf, cond_max,
                     f"M is not positive definite (λmin(M) = {lam:.6g})")
    ok = metric.cond <= cond_max
    detail = f"cond(D M D) = {metric.cond:.6g} with D = diag(M)^-½"
    if not ok:
        detail += (f" > {cond_max:.3g}: too ill-conditioned to check in floating point (the checks' rounding, "
                   f"8 n u κ = {metric.rounding:.3g}, would exceed {ROUNDING_SHARE:g}·η max = "
                   f"{ROUNDING_SHARE * ETA_MAX:.3g} of the guarantee)")
    return Check("M ≻ 0", "Assumption 4.1", ok, metric.cond, cond_max, detail)


def _output_share(checks: list[Check], name: str, Z: np.ndarray, product: tuple[np.ndarray, np.ndarray],
                  bound: float | None, symbol: str, key: str, eps: float) -> float:
    """Append the check of CP = Ĉ or CS = 0 by its effect on ‖y − ŷ‖ over the abstract domain, relative to ε:
    ‖Z‖·sup‖v‖/ε (Z = CP − Ĉ, v = x̂; or Z = CS, v = û); a residual within the rounding of C·X is exact.
    Returns that share (inf when Z ≠ 0 and the domain bound is missing)."""
    exact = cf.within_rounding(Z, product)
    norm = 0.0 if exact else float(np.linalg.norm(Z, 2))
    if exact:
        share, detail = 0.0, "exact to rounding"
    elif bound is None:
        share, detail = np.inf, (f"‖{name.split(' ')[0]}{' − Ĉ' if name.startswith('CP') else ''}‖ = {norm:.3g}, and "
                                 f"abstract_bounds.{key} is not given: its effect ‖·‖‖{symbol}‖ on ‖y − ŷ‖ is "
                                 "not bounded")
    else:
        share = norm * bound / eps
        detail = (f"residual norm {norm:.3g}: adds up to {norm:.3g}·{key} = {share:.3g}·ε to ‖y − ŷ‖")
    checks.append(Check(name, "Assumption 4.1", share <= ETA_MAX, share, ETA_MAX, detail))
    return share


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
        ok = gap <= max(t, 1e-6 * max(1.0, value))
        detail = f"value {value:.6g}, minimum {m:.6g}"
        if not ok and name.startswith("Q"):
            Q, _ = minimal_q(problem, cert)
            detail += (f" at ‖Q‖ = {np.linalg.norm(Q, 2):.6g} against the certificate's {np.linalg.norm(cert.Q, 2):.6g}"
                       " (‖Q‖ x̂max enters ‖u‖ ≤ b: the minimiser may not fit the input bound)")
        out.append(Check(name, source, ok, gap, t, detail, in_verdict=False))
    return out
