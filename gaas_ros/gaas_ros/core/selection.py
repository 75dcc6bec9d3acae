"""Choice of P, Q, R, S (Assumption 4.1 and the Remark after Cor. 4.3), by linear algebra.

Each affine family X(θ) = X0 + Σ θ_i X_i holds every solution of an equation, so the SDP
(synthesis.py) can pick the member that is best for its objective.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import InputError
from .linalg import null_space
from .systems import LTI, Problem

_RTOL = 1e-9


@dataclass(frozen=True)
class Affine:
    """An affine family of matrices X(θ) = base + Σ θ_i basis[i]."""

    base: np.ndarray
    basis: tuple[np.ndarray, ...] = ()


@dataclass(frozen=True)
class Selection:
    """P, Q, R, S families and how they were obtained (reported to the user)."""

    P: np.ndarray
    Q: Affine
    SR: tuple[Affine, Affine]          # S(θ), R(θ) share θ
    pq_exact: bool                     # A P − P Â + B Q = 0 with C P = Ĉ solved exactly (r̄1 = 0)
    sr_exact: bool                     # the Remark's system solved exactly (r̄2 = 0)
    invariant_zero_at_zero: bool
    notes: list[str] = field(default_factory=list)


def _kron_solve(blocks: list[np.ndarray], rhs: np.ndarray) -> tuple[np.ndarray, bool, np.ndarray]:
    """Least-squares solve of [blocks] z = rhs; returns (min-norm z, exact?, null-space basis)."""
    L = np.hstack(blocks) if len(blocks) > 1 else blocks[0]
    z, *_ = np.linalg.lstsq(L, rhs, rcond=None)
    scale = max(1.0, np.abs(L).max(), np.abs(rhs).max())
    exact = bool(np.linalg.norm(L @ z - rhs) <= _RTOL * scale * max(1, L.shape[1]))
    null = null_space(L, rcond=1e-10) if L.size else np.zeros((0, 0))
    return _cleaned(z), exact, _cleaned(null)


def _cleaned(X: np.ndarray) -> np.ndarray:
    """X with rounding noise (|x| ≤ 1e-12 max|X|) set to exactly 0.

    A least-squares solution carries ~1e-16 where the exact one has zeros; left in, a Q or an
    AP − PÂ + BQ of 1e-16 counts as ≠ 0, so xhat_max would be demanded and r̄1 would enter the budget.
    """
    if not X.size:
        return X
    out = X.copy()
    out[np.abs(out) <= 1e-12 * np.abs(out).max()] = 0.0
    return out


def _unvec(z: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    return z.reshape(shape, order="F")


def invariant_zero_at_zero(sys: LTI) -> bool:
    """True when the Rosenbrock matrix [A B; C 0] loses rank at s = 0 (an invariant zero at zero).

    Compared with its normal rank (its rank at a generic s), so non-square systems are handled.
    """
    n, m, p = sys.n, sys.m, sys.p

    def rank_at(s: complex) -> int:
        top = np.hstack([s * np.eye(n) - sys.A, -sys.B])
        bottom = np.hstack([sys.C, np.zeros((p, m))])
        return int(np.linalg.matrix_rank(np.vstack([top, bottom]), tol=1e-9 * max(1.0, np.abs(sys.A).max())))

    rng = np.random.default_rng(0)
    normal = max(rank_at(complex(*rng.normal(size=2))) for _ in range(3))
    return rank_at(0.0) < normal


def select(problem: Problem) -> Selection:
    """Solve for P, Q (eq. linear QRS select 1 with CP = Ĉ) and R, S (the Remark), reporting exactness."""
    c, a = problem.concrete, problem.abstract
    n, m, nr, mr, p = c.n, c.m, a.n, a.m, c.p
    notes: list[str] = []

    # P, Q: [I⊗A − Âᵀ⊗I, I⊗B; I⊗C, 0] [vec P; vec Q] = [0; vec Ĉ]  (column-major vec).
    In, Inr = np.eye(n), np.eye(nr)
    top = [np.kron(Inr, c.A) - np.kron(a.A.T, In), np.kron(Inr, c.B)]
    bot = [np.kron(Inr, c.C), np.zeros((p * nr, m * nr))]
    rhs = np.concatenate([np.zeros(n * nr), a.C.reshape(-1, order="F")])
    z, pq_exact, _ = _kron_solve([np.vstack([top[0], bot[0]]), np.vstack([top[1], bot[1]])], rhs)
    if pq_exact:
        P = _unvec(z[: n * nr], (n, nr))
        Q = Affine(_unvec(z[n * nr:], (m, nr)))
        notes.append("P, Q solve A P − P Â + B Q = 0 with C P = Ĉ to a relative 1e-9 (r̄1 as verified: 0, or "
                     "what the solve leaves in floating point)")
    else:
        P, Q = _closest_pq(problem)
        notes.append("A P − P Â + B Q = 0 with C P = Ĉ has no solution: P minimises ‖A P − P Â + B Q‖ "
                     "subject to C P = Ĉ, and Q is chosen with M by eq. (linear QRS select 1), so r̄1 > 0")

    zero = invariant_zero_at_zero(c)
    # R, S: [I⊗A, I⊗B; I⊗C, 0] [vec S; vec R] = [vec(P B̂); 0]  (the Remark).
    Imr = np.eye(mr)
    blocks = [np.vstack([np.kron(Imr, c.A), np.kron(Imr, c.C)]),
              np.vstack([np.kron(Imr, c.B), np.zeros((p * mr, m * mr))])]
    rhs = np.concatenate([(P @ a.B).reshape(-1, order="F"), np.zeros(p * mr)])
    z, sr_exact, null = _kron_solve(blocks, rhs)
    ns = n * mr
    if sr_exact:
        S0, R0 = _unvec(z[:ns], (n, mr)), _unvec(z[ns:], (m, mr))
        sb = tuple(_unvec(v[:ns], (n, mr)) for v in null.T)
        rb = tuple(_unvec(v[ns:], (m, mr)) for v in null.T)
        notes.append("R, S solve the Remark's system [A B; C 0][S; R] = [P B̂; 0] to a relative 1e-9 (r̄2 as verified: "
                     "0, or what the solve leaves in floating point)"
                     + (f"; {len(sb)}-dimensional family of solutions, S picked by the SDP" if sb else ""))
    else:
        # Any S with C S = 0 and any R; eq. (linear QRS select 2) picks them with M.
        NC = null_space(c.C) if p else np.eye(n)
        S0, R0 = np.zeros((n, mr)), np.zeros((m, mr))
        sb = tuple(np.outer(NC[:, k], np.eye(mr)[j]) for k in range(NC.shape[1]) for j in range(mr))
        sb = sb + tuple(np.zeros((n, mr)) for _ in range(m * mr))
        rb = tuple(np.zeros((m, mr)) for _ in range(NC.shape[1] * mr)) + tuple(
            np.outer(np.eye(m)[i], np.eye(mr)[j]) for j in range(mr) for i in range(m))
        notes.append("the Remark's system [A B; C 0][S; R] = [P B̂; 0] has no solution"
                     + (" (the concrete system has an invariant zero at zero)" if zero else "")
                     + ": R, S minimise eq. (linear QRS select 2) with M, so r̄2 > 0")
    return Selection(P, Q, (Affine(S0, sb), Affine(R0, rb)), pq_exact, sr_exact, zero, notes)


def _closest_pq(problem: Problem) -> tuple[np.ndarray, Affine]:
    """P with C P = Ĉ minimising min_Q ‖A P − P Â + B Q‖ (spectral norm); Q left free for the SDP."""
    import cvxpy as cp          # only here: an exact P, Q needs none

    from .sdp import solve_problem

    c, a = problem.concrete, problem.abstract
    P = cp.Variable((c.n, a.n))
    Q = cp.Variable((c.m, a.n))
    cons = [c.C @ P == a.C]
    prob = cp.Problem(cp.Minimize(cp.sigma_max(c.A @ P - P @ a.A + c.B @ Q)), cons)
    status = solve_problem(prob)
    if P.value is None or np.linalg.norm(c.C @ P.value - a.C) > 1e-6 * max(1.0, np.abs(a.C).max()):
        raise InputError(f"abstract.C: C P = Ĉ has no solution (solver status {status}): the rows of abstract.C "
                         "must lie in the row space of concrete.C")
    P0 = P.value + np.linalg.pinv(c.C) @ (a.C - c.C @ P.value)   # C P0 = Ĉ to rounding
    basis = tuple(np.outer(np.eye(c.m)[i], np.eye(a.n)[j]) for j in range(a.n) for i in range(c.m))
    return P0, Affine(np.zeros((c.m, a.n)), basis)
