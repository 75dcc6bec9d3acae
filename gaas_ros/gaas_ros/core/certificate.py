"""The gAAS certificate and every formula of the paper's Section 4, each in one function.

Equation labels refer to the paper, "Hierarchical Control for Continuous-time Systems via General Approximate
Alternating Simulation Relations" (its LaTeX labels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from .systems import LTI, Problem, as_matrix, as_positive

if TYPE_CHECKING:
    import cvxpy as cp

# The drift residuals' matrices: numbers, or in the synthesis SDP expressions in cvxpy's variables (either:
# a feedthrough without free parameters is a matrix there too).
Mat = TypeVar("Mat", np.ndarray, "cp.Expression", "np.ndarray | cp.Expression")


@dataclass(frozen=True)
class Certificate:
    """(M, K, a1, P, Q, R, S) of V_g and u_g (eqs. linear simulation function, linear explicit interface function)."""

    M: np.ndarray
    K: np.ndarray
    a1: float
    P: np.ndarray
    Q: np.ndarray
    R: np.ndarray
    S: np.ndarray

    @classmethod
    def build(cls, problem: Problem, M: object, K: object, a1: object, P: object, Q: object, R: object,
              S: object, where: str = "certificate") -> "Certificate":
        """Validate shapes against `problem` and return the certificate."""
        c, a = problem.concrete, problem.abstract
        n, m, nr, mr = c.n, c.m, a.n, a.m
        return cls(
            M=as_matrix(M, f"{where}.M", (n, n)),
            K=as_matrix(K, f"{where}.K", (m, n)),
            a1=as_positive(a1, f"{where}.a1"),
            P=as_matrix(P, f"{where}.P", (n, nr)),
            Q=as_matrix(Q, f"{where}.Q", (m, nr)),
            R=as_matrix(R, f"{where}.R", (m, mr)),
            S=as_matrix(S, f"{where}.S", (n, mr)),
        )

    def baseline(self, R: np.ndarray) -> "Certificate":
        """The Girard & Pappas 2009 special case: S = 0 with its own R."""
        return Certificate(self.M, self.K, self.a1, self.P, self.Q, R, np.zeros_like(self.S))

    def to_dict(self) -> dict[str, object]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else float(v))
                for k, v in self.__dict__.items()}


def sqrtm_psd(M: np.ndarray) -> np.ndarray:
    """Symmetric square root M^{1/2} of a positive semidefinite matrix."""
    w, V = np.linalg.eigh((M + M.T) / 2)
    return (V * np.sqrt(np.clip(w, 0.0, None))) @ V.T


@dataclass(frozen=True)
class Metric:
    """M ≻ 0 as M = Fᵀ F, F = Lᵀ D⁻¹: D = diag(M)^{-1/2} equilibrates M (D M D has a unit diagonal) and
    D M D = L Lᵀ (Cholesky). Computed so, what is derived from M rounds alike however the states are scaled
    (x → T x, T diagonal, changes D and leaves D M D alone); the rounding error, relative, is of the order
    n u κ with κ = cond(D M D) (docs/verification.md)."""

    d: np.ndarray          # the diagonal of D
    L: np.ndarray          # Cholesky factor of D M D
    cond: float            # κ = cond(D M D)

    @classmethod
    def of(cls, M: np.ndarray) -> "Metric | None":
        """The factored M, or None when M is not (numerically) positive definite."""
        M = (np.asarray(M, dtype=float) + np.asarray(M, dtype=float).T) / 2
        diag = np.diag(M)
        if not (np.all(np.isfinite(M)) and np.all(diag > 0)):
            return None
        d = 1.0 / np.sqrt(diag)
        Mt = M * np.outer(d, d)
        lam = np.linalg.eigvalsh(Mt)
        if not lam.min() > 0:
            return None
        try:
            L = np.linalg.cholesky(Mt)
        except np.linalg.LinAlgError:
            return None
        return cls(d, L, float(lam.max() / lam.min()))

    @property
    def rounding(self) -> float:
        """A bound on the relative rounding error of what is computed through the factor: 8 n u κ."""
        return 8 * len(self.d) * np.finfo(float).eps * self.cond

    def factor(self) -> tuple[np.ndarray, np.ndarray]:
        """(F, F⁻¹) with M = Fᵀ F: ‖F v‖ = ‖v‖_M and ‖F Z F⁻¹‖ = ‖M^{1/2} Z M^{-1/2}‖."""
        F = self.L.T / self.d
        return F, np.linalg.solve(self.L.T, np.eye(len(self.d))) * self.d[:, None]

    def inverse_gain(self, X: np.ndarray) -> float:
        """λmax(X M⁻¹ Xᵀ) = sup_{vᵀMv ≤ 1} ‖X v‖²."""
        if not X.size:
            return 0.0
        Z = np.linalg.solve(self.L, (X * self.d).T)
        return float(np.linalg.norm(Z, 2) ** 2)

    def relative_eigvalsh(self, A: np.ndarray) -> np.ndarray:
        """The eigenvalues of A v = λ M v (A symmetric), ascending."""
        At = ((A + A.T) / 2) * np.outer(self.d, self.d)
        Z = np.linalg.solve(self.L, np.linalg.solve(self.L, At).T)
        return np.linalg.eigvalsh((Z + Z.T) / 2)


# --- V_g and u_g ----------------------------------------------------------------------------

# Vectors are rows here: x, x̂, û may be single samples (1-D) or stacks of samples (2-D, one per row).

def tracking_error(cert: Certificate, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray) -> np.ndarray:
    """e = x − P x̂ − S û (proof of Thm 4.2)."""
    return x - xhat @ cert.P.T - uhat @ cert.S.T


def simulation_function(cert: Certificate, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray):
    """V_g = sqrt(eᵀ M e) (eq. linear simulation function); a float for one sample, an array for a stack."""
    e = tracking_error(cert, x, xhat, uhat)
    if e.ndim == 1:
        return math.sqrt(max(float(e @ cert.M @ e), 0.0))
    return np.sqrt(np.clip(np.einsum("...i,ij,...j->...", e, cert.M, e), 0.0, None))


def interface_input(cert: Certificate, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray) -> np.ndarray:
    """u_g = K(x − P x̂ − S û) + Q x̂ + R û (eq. linear explicit interface function)."""
    return tracking_error(cert, x, xhat, uhat) @ cert.K.T + xhat @ cert.Q.T + uhat @ cert.R.T


def saturate(u: np.ndarray, bound: float) -> tuple[np.ndarray, bool]:
    """Radial projection onto B_m(b); returns (u, whether it was clipped)."""
    norm = float(np.linalg.norm(u))
    return (u * (bound / norm), True) if norm > bound else (u, False)


# --- Lyapunov inequality --------------------------------------------------------------------

def lyapunov_matrix(sys: LTI, cert: Certificate) -> np.ndarray:
    """(A + BK)ᵀM + M(A + BK) + a1 M, negative definite by eq. (linear Lyapunov ineq)."""
    Acl = sys.A + sys.B @ cert.K
    L = Acl.T @ cert.M + cert.M @ Acl + cert.a1 * cert.M
    return (L + L.T) / 2


def decay_rates(sys: LTI, M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The generalized eigenvalues of (−L0, M), L0 = (A+BK)ᵀM + M(A+BK), ascending; the smallest is
    sup{a1 : (A+BK)ᵀM + M(A+BK) ≺ −a1 M} (eq. linear Lyapunov ineq). Computed through `Metric`, so alike
    however the states are scaled; raises LinAlgError if M is not positive definite."""
    metric = Metric.of(M)
    if metric is None:
        raise np.linalg.LinAlgError("M is not positive definite")
    Acl = sys.A + sys.B @ K
    return metric.relative_eigvalsh(-(Acl.T @ M + M @ Acl))


def largest_decay_rate(sys: LTI, M: np.ndarray, K: np.ndarray) -> float:
    """sup{a1 : (A+BK)ᵀM + M(A+BK) ≺ −a1 M} (eq. linear Lyapunov ineq)."""
    return float(decay_rates(sys, M, K).min())


# --- r̄1, r̄2, r̄3 (Thm 4.2) -----------------------------------------------------------------

def drift_residual_state(problem: Problem, P: np.ndarray, Q: Mat) -> Mat:
    """AP − PÂ + BQ (the matrix inside eq. linear bounded var1)."""
    c, a = problem.concrete, problem.abstract
    return c.A @ P - P @ a.A + c.B @ Q


def drift_residual_input(problem: Problem, P: np.ndarray, R: Mat, S: Mat) -> Mat:
    """AS + BR − PB̂ (the matrix inside eq. linear bounded var2)."""
    c, a = problem.concrete, problem.abstract
    return c.A @ S + c.B @ R - P @ a.B


def weighted_norm(M: np.ndarray, Z: np.ndarray) -> float:
    """‖M^{1/2} Z‖ = √λmax(Zᵀ M Z) (spectral norm): no square root of M, so it rounds alike however the
    states are scaled (Z → T Z, M → T⁻ᵀ M T⁻¹ leave Zᵀ M Z alone)."""
    if not Z.size:
        return 0.0
    G = Z.T @ M @ Z
    return math.sqrt(max(float(np.linalg.eigvalsh((G + G.T) / 2).max()), 0.0))


def rbar1(problem: Problem, cert: Certificate) -> float:
    """r̄1 = ‖M^{1/2}(AP − PÂ + BQ)‖ at the certificate's Q (eq. linear bounded var1)."""
    c, a = problem.concrete, problem.abstract
    Z = _rounding_zero(drift_residual_state(problem, cert.P, cert.Q), (c.A, cert.P), (cert.P, a.A), (c.B, cert.Q))
    return weighted_norm(cert.M, Z)


def rbar2(problem: Problem, cert: Certificate) -> float:
    """r̄2 = ‖M^{1/2}(AS + BR − PB̂)‖ at the certificate's R, S (eq. linear bounded var2)."""
    c, a = problem.concrete, problem.abstract
    Z = _rounding_zero(drift_residual_input(problem, cert.P, cert.R, cert.S), (c.A, cert.S), (c.B, cert.R),
                       (cert.P, a.B))
    return weighted_norm(cert.M, Z)


def _rounding_zero(Z: np.ndarray, *products: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """Z = Σ ±X Y, or 0 when it is `within_rounding` of its products.

    An exact solution of AP − PÂ + BQ = 0 (or the Remark's system) in floating point leaves ~1e-16;
    counted as r̄ > 0 it would demand an abstract_bounds entry and put r̄‖·‖ into the budget.
    """
    return np.zeros_like(Z) if within_rounding(Z, *products) else Z


def within_rounding(Z: np.ndarray, *products: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether every entry of Z = Σ ±X Y (minus a constant) is within the rounding error of its own products,
    |Z_ij| ≤ 64 k u Σ (|X||Y|)_ij (k the inner dimension, u the unit roundoff). The bound is per entry, so a
    small but real residual next to large terms elsewhere is kept; it scales with X and Y, so a rescaling of
    the states leaves the answer alone."""
    if not Z.size:
        return True
    bound = sum(64 * max(1, X.shape[1]) * np.finfo(float).eps * (np.abs(X) @ np.abs(Y)) for X, Y in products)
    return bool(np.all(np.abs(Z) <= bound))


def rbar3(cert: Certificate) -> float:
    """r̄3 = ‖M^{1/2} S‖ (eq. linear bounded var3)."""
    return weighted_norm(cert.M, cert.S)


def rbar_w(problem: Problem, cert: Certificate) -> float:
    """r̄_w = ‖M^{1/2} E‖: dV_g/dt gains at most r̄_w‖w‖ from x' = Ax + Bu + Ew (docs/robustness.md, (R2));
    0 without a declared disturbance."""
    d = problem.disturbance
    return weighted_norm(cert.M, d.E) if d is not None else 0.0


def disturbance_drift(problem: Problem, cert: Certificate) -> float:
    """r̄_w·w̄: the share of r̄max the declared disturbance takes (docs/robustness.md, (R3))."""
    return rbar_w(problem, cert) * problem.w_bar if problem.w_bar else 0.0


def rbar(r1: float, r2: float, r3: float, xhat_norm, uhat_norm, rate_norm):
    """r̄(x̂, û, dû/dt) = r̄1‖x̂‖ + r̄2‖û‖ + r̄3‖dû/dt‖ (Thm 4.2 (i)); norms may be arrays (of one shape). A term
    whose r̄i is 0 is 0 even where its norm is not bounded (inf): it does not enter the relation."""
    total = np.zeros(np.shape(rate_norm)) if np.ndim(rate_norm) else 0.0
    for r, norm in ((r1, xhat_norm), (r2, uhat_norm), (r3, rate_norm)):
        if r:
            total = total + r * norm
    return total


def rate_bound(r1: float, r2: float, r3: float, rbar_max: float,
               xhat_max: float | None, uhat_max: float | None) -> float:
    """Largest ‖dû/dt‖ with r̄(x̂, û, dû/dt) ≤ r̄max on the abstract domain (Thm 4.2 (i)).

    Returns inf when r̄3 = 0 (the input may change at any rate) and -inf when r̄1‖x̂‖ + r̄2‖û‖
    alone may exceed r̄max (or is unbounded because a needed domain bound is missing).
    """
    room = rbar_max - domain_drift(r1, r2, xhat_max, uhat_max)
    if room < 0:
        return -np.inf
    return np.inf if r3 == 0 else room / r3


def largest_disturbance(r1: float, r2: float, r3: float, rw: float, rbar_max: float, rate: float,
                        xhat_max: float | None, uhat_max: float | None) -> float:
    """The largest w̄ with r̄1‖x̂‖ + r̄2‖û‖ + r̄3 ρ + r̄_w w̄ ≤ r̄max on the abstract domain (docs/robustness.md
    (R4)): inf when r̄_w = 0, -inf when the rest alone exceeds r̄max."""
    room = rbar_max - domain_drift(r1, r2, xhat_max, uhat_max) - (r3 * rate if r3 else 0.0)
    if room < 0:
        return -np.inf
    return np.inf if rw == 0 else room / rw



def domain_drift(r1: float, r2: float, xhat_max: float | None, uhat_max: float | None) -> float:
    """sup of r̄1‖x̂‖ + r̄2‖û‖ on the abstract domain (Thm 4.2 (i)); inf if a needed bound is missing."""
    return _domain_term(r1, xhat_max) + _domain_term(r2, uhat_max)


def _domain_term(r: float, bound: float | None) -> float:
    if r == 0:
        return 0.0
    return np.inf if bound is None else r * bound


def drift_budget(a1: float, epsilon: float, fraction: float = 1.0) -> float:
    """r̄max = f·a1 ε / 2: the largest drift with 2 r̄max / a1 ≤ ε (Thm 4.2 (i)), or its fraction f (the rest
    of ε left for jumps)."""
    return fraction * a1 * epsilon / 2


def drift_level(rbar_max: float, a1: float) -> float:
    """2 r̄max / a1, the level V_g decays to (Thm 4.2 (i): must be ≤ ε)."""
    return 2.0 * rbar_max / a1


def least_epsilon(problem: Problem, cert: Certificate, rate: float, fraction: float) -> float:
    """The least ε whose budget f·a1 ε / 2 covers r̄1‖x̂‖max + r̄2‖û‖max + r̄_w w̄ + r̄3 ρ at this (M, K, a1)
    (Thm 4.2 (i), docs/robustness.md (R3)).

    M, K and the other conditions do not depend on ε, and ‖u‖ ≤ b only gets easier as ε shrinks;
    0 when r̄1 = r̄2 = r̄3 = 0 (every ε > 0 would do).
    """
    drift = domain_drift(rbar1(problem, cert), rbar2(problem, cert), problem.xhat_max, problem.uhat_max)
    drift += disturbance_drift(problem, cert)
    return drift_level(drift + rbar3(cert) * rate, fraction * cert.a1) * (1 + 1e-9)


def scaled_to_bounds(M: np.ndarray, K: np.ndarray, C: np.ndarray, epsilon: float, beta: float,
                     at_least: float = 1.0) -> np.ndarray:
    """s·M for the least s ≥ at_least with CᵀC ⪯ sM (Assumption 4.1) and ε√λmax(K (sM)⁻¹ Kᵀ) ≤ β
    (eq. input constraint, exact form).

    The Lyapunov inequality is homogeneous in M, so scaling keeps it; r̄3 grows by √s. Used on SDP
    optima (tolerances leave both conditions ~1e-8 off) and on LQR seeds (at_least = 0: the tightest scale).
    """
    W = np.linalg.inv(M)
    s = max(at_least, float(np.linalg.eigvalsh(C @ W @ C.T).max()) if C.size else 0.0,
            epsilon ** 2 * float(np.linalg.eigvalsh(K @ W @ K.T).max()) / beta ** 2)
    return M * (s * (1 + 1e-12)) if s != 1.0 else M


# --- jumps (Cor. 4.3) -----------------------------------------------------------------------

def decay_bound(t: float, t_ref: float, v_ref: float, a1: float, rbar_max: float) -> float:
    """e^{−a1(t−t_ref)/2} V_ref + (1 − e^{−a1(t−t_ref)/2}) 2r̄max/a1 (comparison lemma, proof of Thm 4.2).

    With t_ref = t0 and V_ref = V_g(t0) this is the paper's ω(τ) (Cor. 4.3).
    """
    decay = np.exp(-a1 * max(t - t_ref, 0.0) / 2.0)
    return float(decay * v_ref + (1.0 - decay) * drift_level(rbar_max, a1))


def jump_size(cert: Certificate, delta: np.ndarray) -> float:
    """sqrt(δᵀ Sᵀ M S δ) = ‖M^{1/2} S δ‖, the largest change of V_g a jump δ of û can cause (proof of Cor. 4.3)."""
    return weighted_norm(cert.M, cert.S @ delta.reshape(-1, 1))


def jump_allowed(size: float, omega: float, epsilon: float, fraction: float = 1.0) -> bool:
    """δᵀSᵀMSδ ≤ (ε − ω(τ))² with ε − ω(τ) ≥ 0 (eq. jump set restrict, in its sound square-root form); with a
    jump fraction f < 1, ‖M^{1/2}Sδ‖ ≤ f (ε − ω) (the zero-order hold's class, docs/sampled_data.md §1)."""
    return omega <= epsilon and size <= fraction * (epsilon - omega)


def jump_norm_allowance(omega: float, epsilon: float, r3: float) -> float:
    """A sufficient bound on ‖δ‖: (ε − ω)/r̄3, since ‖M^{1/2}Sδ‖ ≤ r̄3‖δ‖ (eq. jump set restrict)."""
    return np.inf if r3 == 0 else max(epsilon - omega, 0.0) / r3


# --- input bound (eq. input constraint) -----------------------------------------------------

def input_bound_paper(cert: Certificate, epsilon: float, xhat_max: float | None, uhat_max: float | None) -> float:
    """‖K‖ε/√λmin(M) + ‖Q‖‖x̂‖max + ‖R‖‖û‖max (eq. input constraint, as the paper bounds it)."""
    lam = float(np.linalg.eigvalsh(cert.M).min())
    if lam <= 0:
        return np.inf
    return float(np.linalg.norm(cert.K, 2) * epsilon / np.sqrt(lam)) + _feedthrough(cert, xhat_max, uhat_max)


def input_bound_exact(cert: Certificate, epsilon: float, xhat_max: float | None, uhat_max: float | None) -> float:
    """sup_{eᵀMe ≤ ε²} ‖Ke‖ + ‖Q‖‖x̂‖max + ‖R‖‖û‖max, with the sup = ε √λmax(K M⁻¹ Kᵀ)."""
    metric = Metric.of(cert.M)
    if metric is None:
        return np.inf
    return float(epsilon * math.sqrt(metric.inverse_gain(cert.K))) + _feedthrough(cert, xhat_max, uhat_max)


def _feedthrough(cert: Certificate, xhat_max: float | None, uhat_max: float | None) -> float:
    return (_domain_term(float(np.linalg.norm(cert.Q, 2)), xhat_max)
            + _domain_term(float(np.linalg.norm(cert.R, 2)), uhat_max))

