"""Sampled-data certificate: V_g ≤ ε for the zero-order-hold loop at step h, between samples too.

The derivation, with every step and the equation numbers (S1)–(S15) cited below, is in
docs/sampled_data.md; a declared disturbance x' = Ax + Bu + Ew, ‖w‖ ≤ w̄ (docs/robustness.md) enters c(h)
only (S15), and the abstract signals' rate is that of r̄max − r̄_w w̄ (R3). Norms: ‖v‖_M = ‖M^{1/2} v‖ and, for a map of the error, ‖Z‖_M = ‖M^{1/2} Z M^{-1/2}‖.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InputError
from .linalg import null_space
from .relation import Relation
from .systems import Problem, zoh

GRID = 64                    # subintervals per step for the rigorous sup / integral bounds (S5)
DEFAULT_JUMP_FRACTION = 0.5  # `gaas max-step`: jumps may use half of the Corollary's allowance ε − ω(τ⁻)
                             # (docs/sampled_data.md §1); a run's own f is core/governor.jump_fraction


@dataclass(frozen=True)
class SampledCertificate:
    h: float
    epsilon: float
    contraction: float              # ρ = ‖Φ + ΓK‖_M (S3)
    intersample_gain: float         # G ≥ sup_{s ≤ h} ‖Φ(s) + Γ(s)K‖_M (S6)
    intersample_drift: float        # c(h): what w, the held input and a declared Ew add over one step (S7, S15)
    jump_gain: float                # J ≥ sup_{θ ≤ h} ‖M^{1/2}(Φ(θ)S + Γ(θ)R)(M^{1/2}S)^+‖ (S9)
    jump_envelope: float            # κ = G J e^{2λh} (S10)
    decay_rate: float               # λ ≤ −ln(ρ)/h used in the jump envelope (S10)
    sampled_drift_level: float      # V∞ = c(h)/(1 − ρ), at samples (S4)
    drift_level: float              # G V∞ + c(h), between samples: the analogue of 2 r̄max/a1 (S8)
    continuous_drift_level: float   # 2 r̄max / a1 (Thm 4.2)
    rate_bound: float               # ‖dû/dt‖ admitted (Thm 4.2 (i) with r̄max − r̄_w w̄, as the continuous certificate)
    jump_fraction: float            # f: jumps admitted with ‖M^{1/2}Sδ‖ ≤ f (ε − ω(τ⁻)) (S11)
    jump_fraction_certified: float  # the largest f this h certifies (S14); -inf if none
    worst_bound: float              # W: sup_t of the bound on V_g (S13)
    worst_time: float               # t − t0 where W is reached (inf: the settled limit)
    holds: bool                     # ρ < 1 and W ≤ ε
    dominant: str                   # the largest term of W: drift, intersample, jumps, or contraction
    terms: dict[str, float] = field(default_factory=dict)   # drift / intersample / jumps at the worst time
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


# --- M-weighted norms ---------------------------------------------------------------------------

def induced_norm(Mh: np.ndarray, Mhi: np.ndarray, Z: np.ndarray) -> float:
    """‖Z‖_M = ‖M^{1/2} Z M^{-1/2}‖, the gain of Z from ‖·‖_M to ‖·‖_M (S1)."""
    return float(np.linalg.norm(Mh @ Z @ Mhi, 2))


def log_norm(Mh: np.ndarray, Mhi: np.ndarray, A: np.ndarray) -> float:
    """μ_M(A) = λmax(sym(M^{1/2} A M^{-1/2})), so ‖e^{Aτ}‖_M ≤ e^{μ τ} (S5)."""
    T = Mh @ A @ Mhi
    return float(np.linalg.eigvalsh((T + T.T) / 2).max())


def sup_bound(values: np.ndarray, dt: float, mu: float, drive: float) -> float:
    """Rigorous sup over [0, h] of f(s_j + δ) ≤ e^{μ⁺δ}(f(s_j) + δ·drive), from samples f(s_j) on a grid (S5)."""
    grow = np.exp(max(mu, 0.0) * dt)
    return float(max(values[-1], (grow * (values[:-1] + dt * drive)).max()))


def upper_integral(values: np.ndarray, dt: float, mu: float) -> float:
    """Upper Riemann sum of ∫_0^h f with f(τ_j + δ) ≤ e^{μ⁺δ} f(τ_j) (S5)."""
    return float(np.exp(max(mu, 0.0) * dt) * dt * values[:-1].sum())


def gain_integral(Mh: np.ndarray, Phi: np.ndarray, Z: np.ndarray, dt: float, mu: float) -> float:
    """Upper integral of ‖M^{1/2} e^{Aτ} Z‖ over the grid of Φ(τ_j) = e^{Aτ_j} (S5); for Z = E it is β(h) of a
    declared disturbance (docs/robustness.md, (R5))."""
    return upper_integral(np.array([float(np.linalg.norm(Mh @ P @ Z, 2)) for P in Phi]), dt, mu)


def flow(A: np.ndarray, B: np.ndarray, h: float, n_grid: int) -> tuple[np.ndarray, np.ndarray]:
    """Φ(s_j) = e^{A s_j} and Γ(s_j) = ∫_0^{s_j} e^{Aσ} dσ B on s_j = j h / n_grid, exactly (ZOH) (S2)."""
    Pd, Gd = zoh(A, B, h / n_grid)
    Phi, Gam = [np.eye(A.shape[0])], [np.zeros_like(B)]
    for _ in range(n_grid):
        Gam.append(Gd + Pd @ Gam[-1])         # Γ(s + δ) = Γ(δ) + e^{Aδ} Γ(s)
        Phi.append(Pd @ Phi[-1])
    return np.array(Phi), np.array(Gam)


# --- the per-step quantities --------------------------------------------------------------------

@dataclass(frozen=True)
class _Step:
    rho: float
    G: float
    c: float
    J: float
    notes: tuple[str, ...]


def _abstract_speed(problem: Problem) -> float:
    """sup ‖dx̂/dt‖ ≤ ‖Â‖ x̂max + ‖B̂‖ ûmax on the abstract domain (S7); inf if a needed bound is missing."""
    a = problem.abstract
    return cf.domain_drift(float(np.linalg.norm(a.A, 2)), float(np.linalg.norm(a.B, 2)),
                           problem.xhat_max, problem.uhat_max)


def _jump_map(cert: Certificate, F: np.ndarray) -> tuple[np.ndarray | None, str]:
    """(F S)^+ (M = FᵀF, so ‖F S δ‖ = ‖M^{1/2} S δ‖), or None when a jump in ker S moves R û (the held input lags
    it, V_g does not see it) (S9)."""
    MS = F @ cert.S
    pinv = np.linalg.pinv(MS)
    kernel = null_space(MS) if MS.size else np.eye(cert.S.shape[1])
    if kernel.size and np.linalg.norm(cert.R @ kernel, 2) > 1e-12 * max(1.0, float(np.linalg.norm(cert.R, 2))):
        return None, ("a jump δ with S δ = 0 but R δ ≠ 0 changes the interface input and not V_g: "
                      "the Corollary's ‖M^{1/2}Sδ‖ cannot bound its effect on the held loop (only inputs without "
                      "such jumps are covered)")
    return pinv, ""


def _step(relation: Relation, h: float, n_grid: int) -> _Step:
    problem, cert, rate = relation.problem, relation.cert, relation.rate_bound
    c = problem.concrete
    metric = cf.Metric.of(cert.M)
    assert metric is not None, "sampled_certificate checks M ≻ 0 first"
    Mh, Mhi = metric.factor()     # M = FᵀF: ‖v‖_M = ‖F v‖, ‖Z‖_M = ‖F Z F⁻¹‖, alike in any state units
    mu = log_norm(Mh, Mhi, c.A)
    dt = h / n_grid
    Phi, Gam = flow(c.A, c.B, h, n_grid)
    Psi = Phi + Gam @ cert.K                                                   # Φ(s) + Γ(s)K (S2)
    g = np.array([induced_norm(Mh, Mhi, P) for P in Psi])
    rho = g[-1]                                                                # (S3)
    G = sup_bound(g, dt, mu, induced_norm(Mh, Mhi, c.B @ cert.K))              # (S6)
    notes: list[str] = []
    m0 = np.array([induced_norm(Mh, Mhi, P) for P in Phi])                     # ‖e^{Aτ}‖_M
    w_bar = problem.w_bar
    # the abstract signals keep r̄max − r̄_w w̄ (R3); w adds w̄ ∫‖M^{1/2}e^{Aτ}E‖ ≤ w̄ β(h) (S15)
    if w_bar and problem.disturbance is not None:      # (w̄ > 0 only with a declared disturbance)
        budget = relation.budget
        c_drift = budget * upper_integral(m0, dt, mu) + w_bar * gain_integral(Mh, Phi, problem.disturbance.E, dt, mu)
        if rate == -np.inf:
            c_drift = np.inf
            notes.append(f"the disturbance's share r̄_w w̄ = {cf.disturbance_drift(problem, cert):.6g} leaves "
                         f"r̄max − r̄_w w̄ = {budget:.6g}, less than r̄1‖x̂‖ + r̄2‖û‖ needs on the abstract domain "
                         "(docs/robustness.md (R3))")
    else:
        c_drift = relation.rbar_max * upper_integral(m0, dt, mu)                        # r̄max ∫‖e^{Aτ}‖_M (S7)
    c_hold = 0.0
    for X, speed, what in ((cert.Q, _abstract_speed(problem), "‖dx̂/dt‖ (abstract_bounds.xhat_max / uhat_max)"),
                           (cert.R, rate, "‖dû/dt‖ (r̄3 = 0: the rate is not bounded)")):
        if not np.any(X):
            continue
        mX = np.array([float(np.linalg.norm(Mh @ P @ c.B @ X, 2)) for P in Phi])
        if not np.isfinite(speed):
            c_hold = np.inf
            if w_bar and speed == -np.inf:
                continue                       # the disturbance took the rate's budget: said above
            notes.append(f"the held input lags x̂, û by Q, R; that needs a bound on {what}, which is missing")
            continue
        tau = np.linspace(0.0, h, n_grid + 1)
        c_hold += speed * upper_integral(mX * (h - tau), dt, mu)               # ∫ (h−τ)‖M^{1/2}e^{Aτ}BX‖ (S7)
    pinv, why = _jump_map(cert, Mh)
    if pinv is None:
        J = np.inf
        notes.append(why)
    else:
        Jv = np.array([float(np.linalg.norm(Mh @ (P @ cert.S + Gm @ cert.R) @ pinv, 2)) for P, Gm in zip(Phi, Gam)])
        J = sup_bound(Jv, dt, mu, float(np.linalg.norm(Mh @ c.B @ cert.R @ pinv, 2)))  # (S9)
    return _Step(float(rho), float(G), float(c_drift + c_hold), float(J), tuple(notes))


@dataclass(frozen=True)
class StepBounds:
    """The held loop over one step h, for a bound propagated from a measured V_g(t_k) (core/governor.py):
    sup_{s ≤ h} V_g(t_k + s) ≤ G V_g(t_k⁺) + c + J Σσ and V_g(t_{k+1}⁻) ≤ ρ V_g(t_k⁺) + c + J Σσ, Σσ the sizes
    ‖M^{1/2}Sδ‖ of the jumps inside the step (S3, S6, S7, S9)."""

    h: float
    rho: float
    G: float
    c: float
    J: float
    notes: tuple[str, ...]

    def governable(self, epsilon: float) -> str | None:
        """None when a bound propagated from measurements keeps V_g ≤ ε with no jumps at all, else the reason:
        ρ < 1, finite c and J, and the level the held loop settles to between samples, G c/(1 − ρ) + c ≤ ε (S8)."""
        if not self.rho < 1:
            return f"ρ = ‖Φ + ΓK‖_M = {self.rho:.6g} ≥ 1: the held loop does not contract at h = {self.h:g} s"
        if not (np.isfinite(self.c) and np.isfinite(self.J)):
            return "; ".join(self.notes) or "the intersample drift or the jump gain is not bounded"
        level = self.G * self.c / (1 - self.rho) + self.c
        if level > epsilon:
            return (f"the held loop settles to {level:.6g} > ε = {epsilon:g} between samples at h = {self.h:g} s "
                    "(G c/(1 − ρ) + c, docs/sampled_data.md (S8))")
        return None


def step_bounds(relation: Relation, h: float, n_grid: int = GRID) -> StepBounds:
    """ρ, G, c(h), J of the held loop at step h (S3, S6, S7, S9; with a declared disturbance S15)."""
    st = _step(relation, h, n_grid)
    return StepBounds(float(h), st.rho, st.G, st.c, st.J, st.notes)


# --- the bound over time --------------------------------------------------------------------------

def envelope_rate(rho: float, h: float, a: float) -> float:
    """λ = min(−ln ρ / h, a1/2, 1/(2h)): the decay rate of the jump envelope κ e^{−λθ} (S10)."""
    return min(-np.log(rho) / h, a, 1.0 / (2.0 * h))


def sup_two_exponentials(A0: float, A1: float, x: float, A2: float, y: float) -> tuple[float, float]:
    """(sup, argmax) over integers k ≥ 0 of A0 + A1 x^k + A2 y^k, 0 < x, y < 1, with k = inf for the limit A0.

    A sum of two exponentials has at most one critical point, so the sup is at k = 0, next to that
    point, or in the limit (S13).
    """
    f = lambda k: A0 + A1 * x ** k + A2 * y ** k  # noqa: E731
    cands = [0.0]
    if x != y and A1 != 0 and A2 != 0:
        rhs = -A2 * np.log(y) / (A1 * np.log(x))
        if rhs > 0:
            k_star = np.log(rhs) / np.log(x / y)
            if np.isfinite(k_star) and k_star > 0:
                cands += [float(np.floor(k_star)), float(np.ceil(k_star))]
    best = max(cands, key=f)
    return (float(f(best)), best) if f(best) >= A0 else (float(A0), np.inf)


@dataclass(frozen=True)
class _Terms:
    """free_k = Fa + Fb ρ^k (S8) and jumps_k / f = Ja + Jb q^k (S12), q = e^{−λh}, exact for every k ≥ 0."""

    Fa: float
    Fb: float
    Ja: float
    Jb: float
    rho: float
    q: float

    def worst(self, f: float) -> tuple[float, float]:
        """(W, k at W) for jump fraction f (S13)."""
        return sup_two_exponentials(self.Fa + f * self.Ja, self.Fb, self.rho, f * self.Jb, self.q)

    def at(self, k: float, f: float) -> dict[str, float]:
        x = lambda b, r: 0.0 if b == 0 else (0.0 if np.isinf(k) else b * r ** k)  # noqa: E731
        return {"free": self.Fa + x(self.Fb, self.rho), "jumps": f * (self.Ja + x(self.Jb, self.q))}


def _terms(st: _Step, h: float, v0: float, eps: float, L: float, a: float, lam: float, kappa: float,
           v_inf: float) -> _Terms:
    """ω^s_k = V∞ + ρ^k (V0 − V∞) (S4); H(t) = β(1 + (a/λ − 1)(1 − e^{−λt})) − γ e^{−λt} = H∞ − D e^{−λt}
    (S12) is monotone, so its max on [t_k, t_{k+1}] is at t_{k+1} when D ≥ 0 and at t_k otherwise."""
    beta, gamma = eps - L, v0 - L
    H_inf = beta * a / lam
    D = beta * (a / lam - 1.0) + gamma
    q = np.exp(-lam * h)
    Dk = D * q if D >= 0 else D
    return _Terms(st.G * v_inf + st.c, st.G * (v0 - v_inf), kappa * H_inf, -kappa * Dk, st.rho, float(q))


def largest_fraction(T: _Terms, eps: float) -> float:
    """The largest f with W(f) ≤ ε (S14): W is convex and non-decreasing in f, so bisection; -inf if none."""
    if T.worst(0.0)[0] > eps:
        return -np.inf
    if T.Ja <= 0 and T.Jb <= 0:
        return np.inf
    lo, hi = 0.0, 1.0
    while T.worst(hi)[0] <= eps and hi < 1e6:
        lo, hi = hi, 2 * hi
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if T.worst(mid)[0] <= eps else (lo, mid)
    return lo


def sampled_certificate(relation: Relation, h: float, v0: float, jump_fraction: float = DEFAULT_JUMP_FRACTION,
                        n_grid: int = GRID) -> SampledCertificate:
    """The sampled-data check at step h for V_g(t0) = v0, jumps admitted with ‖M^{1/2}Sδ‖ ≤ f (ε − ω(τ⁻))."""
    if not np.isfinite(h) or h <= 0:
        raise InputError(f"step h: expected a positive number of seconds, got {h}")
    if not 0 <= jump_fraction <= 1:          # (also rejects nan)
        raise InputError(f"--jump-fraction: expected a number in [0, 1], got {jump_fraction}")
    problem, cert = relation.problem, relation.cert
    eps, a = problem.epsilon, cert.a1 / 2.0
    rate = relation.rate_bound
    L = relation.drift_level     # ω and the jump room keep r̄max (docs/robustness.md (R3))
    if not np.linalg.eigvalsh((cert.M + cert.M.T) / 2).min() > 0:
        base = dict(h=float(h), epsilon=eps, contraction=np.inf, intersample_gain=np.inf, intersample_drift=np.inf,
                    jump_gain=np.inf, continuous_drift_level=L, rate_bound=rate, jump_fraction=float(jump_fraction))
        return _failed(base, "contraction", ["M is not positive definite: V_g is not a norm of e (`gaas verify`)"])
    st = _step(relation, h, n_grid)
    notes = list(st.notes)
    base = dict(h=float(h), epsilon=eps, contraction=st.rho, intersample_gain=st.G, intersample_drift=st.c,
                jump_gain=st.J, continuous_drift_level=L, rate_bound=rate, jump_fraction=float(jump_fraction))
    if rate == -np.inf or L > eps or v0 > eps:
        within, cite = ("r̄ ≤ r̄max", "") if not problem.w_bar else ("r̄ + r̄_w w̄ ≤ r̄max", "; docs/robustness.md (R3)")
        notes.append(f"the continuous certificate's own conditions fail (2 r̄max/a1 ≤ ε, {within} on the domain, "
                     f"V_g(t0) ≤ ε{cite}): `gaas verify` names them")
        return _failed(base, "drift", notes)
    if not st.rho < 1.0 or not np.isfinite(st.c):          # (also a non-finite ρ from an overflowing e^{Ah})
        if not st.rho < 1.0:
            notes.append(f"ρ = ‖Φ + ΓK‖_M = {st.rho:.6g} ≥ 1: the held loop does not contract in the M-norm at this h")
        return _failed(base, "contraction" if st.rho >= 1.0 else "intersample", notes)
    lam = envelope_rate(st.rho, h, a)
    kappa = st.G * st.J * np.exp(2.0 * lam * h) if st.J > 0 else 0.0         # (S10)
    v_inf = st.c / (1.0 - st.rho)                                              # (S4)
    T = _terms(st, h, v0, eps, L, a, lam, kappa if np.isfinite(kappa) else 0.0, v_inf)
    if not np.isfinite(kappa):
        notes.append("jumps are not covered (jump gain J = inf): the bound is for inputs without jumps")
        f_eff, f_star = 0.0, -np.inf
    else:
        f_eff, f_star = jump_fraction, largest_fraction(T, eps)
    W, k = T.worst(f_eff)                                                      # (S13)
    part = T.at(k, f_eff)
    drift = float(v_inf + (0.0 if np.isinf(k) else st.rho ** k * (v0 - v_inf)))
    terms: dict[str, float] = {"drift": drift, "intersample": part["free"] - drift, "jumps": part["jumps"]}
    holds = bool(W <= eps and (np.isfinite(kappa) or jump_fraction == 0))
    return SampledCertificate(**base, jump_envelope=float(kappa), decay_rate=float(lam), sampled_drift_level=v_inf,
                              drift_level=st.G * v_inf + st.c, jump_fraction_certified=float(f_star),
                              worst_bound=float(W), worst_time=float(k * h), holds=holds,
                              dominant=max(terms, key=terms.__getitem__), terms=terms, notes=notes)


def _failed(base: dict, dominant: str, notes: list[str]) -> SampledCertificate:
    return SampledCertificate(**base, jump_envelope=np.inf, decay_rate=0.0, sampled_drift_level=np.inf,
                              drift_level=np.inf, jump_fraction_certified=-np.inf, worst_bound=np.inf,
                              worst_time=0.0, holds=False, dominant=dominant, notes=notes)


# --- the largest certified step -----------------------------------------------------------------

@dataclass(frozen=True)
class MaxStep:
    h_star: float | None              # None: the check fails already at `lo`
    at_h_star: SampledCertificate | None
    lo: float
    hi: float
    scanned: list[tuple[float, bool]]  # the scan grid and the verdict at each point
    holds_again_above: list[float]     # scanned steps above h* where the check holds again (non-monotone)
    capped: bool                       # the check holds on the whole range: h* = hi is a lower bound

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        d["at_h_star"] = self.at_h_star.to_dict() if self.at_h_star else None
        return d


def max_step(relation: Relation, v0: float,
             jump_fraction: float = DEFAULT_JUMP_FRACTION,
             lo: float = 1e-4, hi: float = 10.0, tol: float = 1e-3, scan: int = 40) -> MaxStep:
    """Largest h with the check holding on all of [lo, h]: a log-spaced scan, then bisection on the first failure.

    The check need not be monotone in h (ρ(h) is not, e.g. for oscillatory A), so h* is the end of the first
    certified interval; later scanned points that hold again are reported, not used. tol is relative.
    """
    if not (np.isfinite(lo) and lo > 0):
        raise InputError(f"--lo: expected a positive step, got {lo}")
    if not (np.isfinite(hi) and hi > lo):
        raise InputError(f"--hi: expected a step larger than --lo = {lo:g}, got {hi}")
    if not (np.isfinite(tol) and 0 < tol < 1):
        raise InputError(f"--tol: expected a relative tolerance in (0, 1), got {tol}")
    check = lambda h: sampled_certificate(relation, h, v0, jump_fraction)  # noqa: E731
    grid = np.geomspace(lo, hi, scan)
    verdicts = [(float(h), check(h).holds) for h in grid]
    if not verdicts[0][1]:
        return MaxStep(None, None, lo, hi, verdicts, [], False)
    first_fail = next((i for i, (_, ok) in enumerate(verdicts) if not ok), None)
    if first_fail is None:
        return MaxStep(hi, check(hi), lo, hi, verdicts, [], True)
    a, b = verdicts[first_fail - 1][0], verdicts[first_fail][0]
    while b - a > tol * a:
        mid = np.sqrt(a * b)
        a, b = (mid, b) if check(mid).holds else (a, mid)
    again = [h for h, ok in verdicts[first_fail:] if ok]
    return MaxStep(a, check(a), lo, hi, verdicts, again, False)


def step_warning(relation: Relation, v0: float, step: float,
                 jump_fraction: float = DEFAULT_JUMP_FRACTION, hint_fraction: float | None = None) -> str | None:
    """One line for `gaas launch` when the sampled check fails at `step` for the run's `jump_fraction` (None when
    it holds); h* in the text is for `hint_fraction` (default: the same; `auto` runs give 0, the smallest they
    can take). Fast: one check, and a coarse max_step only when it fails."""
    at = sampled_certificate(relation, step, v0, jump_fraction)
    if at.holds:
        return None
    hint = jump_fraction if hint_fraction is None else hint_fraction
    m = max_step(relation, v0, hint, lo=min(1e-4, step / 2), hi=max(10.0, 2 * step),
                 tol=1e-2, scan=16)
    cert_h = "no step is certified" if m.h_star is None else f"the certified step is h* = {m.h_star:.4g} s"
    return (f"the step h = {step:g} s is larger than the sampled-data certificate admits ({cert_h}, jumps using "
            f"up to {hint:g} of the Corollary's allowance): ε is not guaranteed between or at samples "
            f"(bound {at.worst_bound:.4g} > ε = {relation.problem.epsilon:g} at f = {jump_fraction:g}; `gaas max-step` "
            "shows the figures)")
