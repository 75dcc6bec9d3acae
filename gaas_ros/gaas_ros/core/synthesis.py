"""Synthesis of (M, K, a1) by SDP with a search over a1; P, Q, R, S from selection.py.

With W = M⁻¹ and Y = K W, for a fixed a1 every condition is an LMI (Schur complements):
  A W + W Aᵀ + B Y + Yᵀ Bᵀ + a1 W ≺ 0                   eq. (linear Lyapunov ineq), congruence by W
  C W Cᵀ ⪯ I                                           CᵀC ⪯ M  (⟺ [[I, C W], [W Cᵀ, W]] ⪰ 0, p×p only)
  [[β² I, ε Y], [ε Yᵀ, W]] ⪰ 0                          ε √λmax(K M⁻¹ Kᵀ) ≤ β   (exact input bound)
  [[γ I, Sᵀ], [S, W]] ⪰ 0                               r̄3² = ‖M^{1/2} S‖² ≤ γ  (eq. linear bounded var3)
  s I ⪯ W, tr W ≤ κ s                                   cond(M) ≤ κ (`condition_bound`: what verify can check)
It is solved in the scaled variables Wn = ε² W, Yn = ε² Y, so that ε itself can be a variable
(t = ε²) for the objective "minimise ε for a given rate". The a1-dependence is bilinear, hence the
outer search over a1: a coarse log grid over the whole a1_range, then a bracket search on log a1
around every local maximum of the grid within A1_NEAR of the best (`_refine`). The objective is not
unimodal: it rises with a1 while the W bound holds the optimum, collapses at a cliff, and solver
tolerances add a few percent of scatter; a solve whose status is not "optimal" or whose verified value
differs from the SDP's own by more than TRUST_RTOL is untrusted: listed in the trace, it neither steers
the search nor gives the ceiling nor wins (the ladder of W bounds and solvers goes on past it). On a flat
top the plateau of a1 within PLATEAU_RTOL of the best is reported (`_edge`).
A ceiling saves SDPs without losing the optimum (max_rate without r̄1, r̄2, r̄_w w̄): raising a1 only adds
a1·W ⪰ 0 to the Lyapunov LMI, so the feasible set shrinks as a1 grows and the SDP's least g cannot
fall: the rate a1ε/(2√g) at a1 is at most rate(a0)·a1/a0, a0 the grid's lowest a1 (solved first;
trusted, with the wide bounds). The rest of the grid is solved from its highest a1 down, and an a1
whose ceiling is below the best verified value by PRUNE_SLACK is not solved (the ceiling stands in for
its value), unless a solved value exceeds its ceiling (the solve at a0 was then wrong: what was skipped
is solved after all). Not with a1_refine = 0, a scan of the grid.

Cost: Clarabel's KKT system holds a dense block of size k(k+1)/2 for every k×k PSD cone, so the
(n + m) and (n + m_r) Schur cones dominate. The input-bound cone is therefore added lazily: solved
without it first, and only if that optimum violates the bound is the SDP solved again with it (an
exact relaxation: an optimum that satisfies the dropped constraint is optimal for the full SDP).
Once needed at one a1 it stays in for the rest of the search. A bisection over a weight (`_bisect_weight`)
re-solves one problem whose weight is a cvxpy Parameter: compiled once per a1, not at every step.

A declared disturbance (x' = Ax + Bu + Ew, ‖w‖ ≤ w̄) adds r̄_w w̄ to the drift, r̄_w = ‖M^{1/2}E‖ = ε‖Mn^{1/2}E‖
(docs/robustness.md): one more bounded square of the budget, with weight w̄, like r̄1 (weight x̂max) and
r̄2 (weight ûmax); max_rate and min_epsilon then leave r̄_w w̄ of r̄max to it. The objective max_disturbance
is the largest w̄ at a given rate: the squares of r̄1, r̄2 and r̄3 (weight ρ = rate) are fixed, the weight of
the E-square (E the declared one, or I) is the variable (`_bisect_weight`); its value is the largest w̄ the
verified certificate tolerates at that rate, and the result's problem carries that w̄.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, cast

import cvxpy as cp
import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InfeasibleError, InputError
from .lqr import lqr_certificates
from .relation import Relation
from .sdp import solve_problem, solved, value_of
from .selection import Affine, Selection, select
from .synthesis_options import OBJECTIVES, SynthesisOptions  # noqa: F401  (public here too)
from .systems import Problem
from .verification import COND_MAX_PER_N, Verification, verify

Progress = Callable[[int, int, str], None]

# Strict inequalities become explicit margins.
LYAPUNOV_MARGIN = 1e-3      # solve the LMI at a1·(1 + margin): the certificate's a1 holds strictly
SAMPLED_ROOM = 5e-4         # the certified a1 is (1 − 5e-4) × the decay rate (M, K) has: room for a ZOH step
SCHUR_MARGIN = 1e-6         # relative slack in CᵀC ⪯ M and in the input bound
# Bounds (lo, hi) keep the SDP well posed, without PSD cones of their own: the Lyapunov LMI is
# tightened to ⪯ −lo·ε²·I (with W ⪰ 0 from the Schur cones this makes W ≻ 0, by the inertia
# theorem), and tr Wn ≤ hi·ε²·n (without it W may grow without end along directions C and K
# ignore). The wide pair comes first (optima with small M lie there); the moderate one, better
# conditioned, when Clarabel fails on it or its solution does not re-verify; SCS, much slower, last.
TIGHT, WIDE = (1e-6, 1e3), (1e-9, 1e6)
LADDER = ((WIDE, "CLARABEL"), (TIGHT, "CLARABEL"), (TIGHT, "SCS"))
A1_XATOL = 0.01             # refinement stops when log a1 is known to ±0.01 (a1 to 1 %; a 40-point grid
                            # over three decades has steps of 19 %)
TRUST_RTOL = 0.01           # a verified value more than 1 % off the SDP's marks the solve untrusted
A1_NEAR = 0.05              # refine every local maximum of the grid within 5 % of the best value
A1_CLIFF = 10.0             # a drop by this factor between neighbours is a cliff (a rise ∝ a1 over a coarse
                            # grid step, e.g. 10^0.75, is a factor 5.6; a cliff drops by orders of magnitude)
PLATEAU_RTOL = TRUST_RTOL   # the plateau: the a1 whose trusted value is within 1 % of the best (the resolution at
                            # which a solve is trusted); its edges are bracketed to A1_XATOL (on a flat top the
                            # best a1 itself is solver noise, the plateau is not: docs/synthesis_search.md)
PRUNE_SLACK = 0.05          # an a1 is skipped only if its ceiling is 5 % below the best verified value (a
                            # trusted solve agrees with its verification to TRUST_RTOL = 1 %)


@dataclass
class SynthesisResult:
    certificate: Certificate
    problem: Problem
    verification: Verification
    objective_value: float                   # admissible ‖dû/dt‖ (max_rate), ε (min_epsilon) or w̄ (max_disturbance)
    selection: Selection
    trace: list[tuple[float, float | None, str]] = field(default_factory=list)   # (a1, value, status)
    solves: int = 0                          # SDPs solved in the search
    a1_plateau: tuple[float, float] | None = None   # the trusted a1 within PLATEAU_RTOL of the best value


@dataclass
class _Search:
    input_cone: bool = False                 # the input-bound cone has been needed once: keep it
    solves: int = 0                          # SDPs solved (a1 values × bound pairs × lazy re-solves)


@dataclass
class _Point:
    a1: float
    value: float
    cert: Certificate | None
    epsilon: float
    status: str
    trusted: bool = True                     # solver status optimal and the verified value agrees with the SDP's
    anchor: float | None = None              # the SDP's rate, when it bounds every larger a1's (the ceiling)


def synthesize(problem: Problem, options: SynthesisOptions = SynthesisOptions(),
               progress: Progress | None = None) -> SynthesisResult:
    """Search a1, solve the SDP at each, re-verify the best certificate with `verify`."""
    if options.objective == "max_disturbance":   # w̄ is what is sought: the declared bound (if any) is not used
        problem = problem.with_disturbance_bound(0.0)
        assert problem.disturbance is not None, "with_disturbance_bound declares one"
        if not np.any(problem.disturbance.E):
            raise InputError("disturbance.E: E = 0, so w enters nowhere and every w̄ is tolerated; "
                             "max_disturbance needs E ≠ 0")
    sel = select(problem)
    _check_domain_bounds(problem, sel)
    _, _, beta = _feedthrough_limits(problem, sel)
    if beta <= 0:      # no a1 can help: ‖u‖ ≤ b fails at e = 0 already
        raise InfeasibleError(
            f"input_bound: b = {problem.input_bound:g} is used up by ‖Q x̂‖ + ‖R û‖ = "
            f"{problem.input_bound - beta:.6g} alone (Q, R from eqs. linear QRS select 1 and 2 with "
            "abstract_bounds); raise input_bound or lower abstract_bounds.xhat_max / uhat_max")
    lo, hi = options.a1_range
    grid = np.geomspace(lo, hi, options.a1_grid)
    total = options.a1_grid + options.a1_refine
    trace: list[tuple[float, float | None, str]] = []
    points: dict[float, _Point | None] = {}
    ceilings: dict[float, float] = {}         # a1 not solved -> its ceiling (stands in for its value)
    search = _Search()
    sign = _sign(options)                     # the search maximises sign · value

    def evaluate(a1: float) -> float | None:
        """The objective at a1 (its ceiling if it was not solved), None when no certificate verifies there."""
        if a1 in ceilings:
            return ceilings[a1]
        if a1 not in points:
            pt = _solve_at(problem, sel, a1, options, search)
            points[a1] = None if np.isnan(pt.value) else pt     # +inf: r̄3 = 0, every rate is admissible
            trace.append((a1, None if points[a1] is None else pt.value, pt.status))
            if progress:
                progress(len(trace), total, f"a1 = {a1:.4g}: " + (
                    "infeasible" if points[a1] is None else f"{_label(options)} = {pt.value:.5g}"
                    + ("" if pt.trusted else " (untrusted, not followed)")))
        found = points[a1]
        return found.value if found is not None and found.trusted else None

    # The lowest a1 first: its SDP rate bounds every other a1's (the ceiling, module docstring); then the
    # grid from the highest a1 down, skipping an a1 whose ceiling is below the best by PRUNE_SLACK while no
    # solved value contradicts the ceiling (a1_refine = 0 is a scan: every grid value solved).
    a0 = float(grid[0])
    evaluate(a0)
    p0 = points[a0]
    anchor = p0.anchor if p0 is not None and options.a1_refine > 0 else None
    ceiling = lambda a1: anchor * a1 / a0  # noqa: E731

    def consistent() -> bool:
        return all(ceiling(a1) * (1 + PRUNE_SLACK) >= pt.value for a1, pt in trusted())

    def trusted() -> list[tuple[float, _Point]]:
        """The solves that may steer the search and win it (an untrusted one is reported in the trace only)."""
        return [(a1, pt) for a1, pt in points.items() if pt is not None and pt.trusted]

    for a1 in map(float, grid[:0:-1]):
        best = max((pt.value for _, pt in trusted()), default=-math.inf)
        if anchor is not None and (cap := ceiling(a1)) * (1 + PRUNE_SLACK) < best and consistent():
            ceilings[a1] = cap
            trace.append((a1, None, f"not solved: rate ≤ {cap:.5g} (the SDP's rate at a1 = {a0:.4g} "
                                    f"× a1/{a0:.4g}), below the best {best:.5g}"))
            if progress:
                progress(len(trace), total, f"a1 = {a1:.4g}: not solved, rate ≤ {cap:.5g}")
        else:
            evaluate(a1)
    values = [evaluate(float(a1)) for a1 in grid]
    feasible = [v for v in values if v is not None]
    if not feasible:
        statuses = sorted({s for _, _, s in trace})
        seeded = _lqr_fallback(problem, sel, options, beta, trace, search.solves)
        if seeded is None and (verified := [pt for pt in points.values() if pt is not None]):
            return _result(problem, max(verified, key=lambda pt: sign * pt.value), options, sel, trace, search,
                           "no solve of the a1 search was trusted and no LQR-seeded certificate verifies: this "
                           "certificate is the best verified one of an untrusted solve (sound, as verified, but "
                           "not known to be near the optimum)")
        if seeded is None:
            raise InfeasibleError(
                f"no certificate found for a1 in [{lo:g}, {hi:g}] ({options.a1_grid} log-spaced values; solver "
                f"status {', '.join(statuses)}; no LQR-seeded certificate verifies either); try a wider "
                "synthesis.a1_range, a larger input_bound or a larger epsilon")
        return seeded
    score = lambda a1: -np.inf if (v := evaluate(a1)) is None else sign * v  # noqa: E731
    _refine(score, [float(a1) for a1 in grid], options.a1_refine)
    if ceilings and not consistent():          # a solve contradicted the ceiling: solve what it skipped
        for a1 in list(ceilings):
            del ceilings[a1]
            evaluate(a1)
    plateau = None
    if options.a1_refine > 0 and trusted() and all(math.isfinite(pt.value) for _, pt in trusted()):
        # On a flat top the best a1 moves with the solver's scatter (and so with the BLAS kernel); the plateau
        # of a1 within PLATEAU_RTOL of the best does much less: it is reported.
        a_best = max(trusted(), key=lambda item: sign * item[1].value)[0]

        def edge(side: int) -> float:         # (the second side sees what the first one solved)
            return _edge(score, sorted(set(points) | set(ceilings)), a_best, side, PLATEAU_RTOL)

        plateau = (edge(-1), edge(1))
    winner = max((pt for _, pt in trusted()), key=lambda pt: sign * pt.value)
    result = _result(problem, winner, options, sel, trace, search)
    result.a1_plateau = plateau
    return result


def _sign(options: SynthesisOptions) -> float:
    """+1 where the objective is maximised (max_rate, max_disturbance), −1 where minimised (min_epsilon)."""
    return -1.0 if options.objective == "min_epsilon" else 1.0


def _w_rate(options: SynthesisOptions) -> float | None:
    """The rate at which max_disturbance seeks w̄ (verify's `rate`), None for the other objectives."""
    return float(options.required_rate) if options.objective == "max_disturbance" else None


def _result(problem: Problem, winner: _Point, options: SynthesisOptions, sel: Selection, trace: list,
            search: _Search, note: str | None = None) -> SynthesisResult:
    """The winner re-verified as the synthesis result (max_disturbance: on the problem with its w̄)."""
    assert winner.cert is not None, "a point with a value has its certificate"
    final_problem = problem.with_epsilon(winner.epsilon)
    if options.objective == "max_disturbance":
        final_problem = final_problem.with_disturbance_bound(winner.value)
    rmax = cf.drift_budget(winner.a1, winner.epsilon, options.drift_fraction)
    rate = _w_rate(options)
    report = verify(final_problem, winner.cert, rbar_max=rmax, rate=rate)
    if not report.passed or (rate is not None and not report.bounds.rate_bound >= rate):
        failed = "; ".join(f"{c.name}: {c.detail}" for c in report.checks if c.in_verdict and not c.passed)
        raise InfeasibleError(f"the SDP solution at a1 = {winner.a1:g} ({winner.status}) failed re-verification: "
                              f"{failed or f'admits ‖dû/dt‖ ≤ {report.bounds.rate_bound:.6g} < {rate:g}'}")
    cert, report = _polished_q(final_problem, winner.cert, report, rmax, rate)
    report.notes.extend(sel.notes + ([note] if note else []))
    value = {"max_rate": report.bounds.rate_bound, "min_epsilon": winner.epsilon,
             "max_disturbance": final_problem.w_bar}[options.objective]
    return SynthesisResult(cert, final_problem, report, float(value), sel, trace, search.solves)


def _polished_q(problem: Problem, cert: Certificate, report: Verification, rmax: float,
                rate: float | None = None) -> tuple[Certificate, Verification]:
    """Q replaced by the paper's minimiser at the final M (eq. linear QRS select 1) where that verifies and
    admits at least the same rate: the SDP picks Q with its W-variables under ‖Q‖ ≤ the particular
    solution's, so at the final M another Q may leave less r̄1. (At the problem's w̄ a larger rate bound is a
    larger w̄ at `rate` too.)"""
    if report.bounds.rbar1 == 0:
        return cert, report
    from .minimisers import minimal_q

    Q, _ = minimal_q(problem, cert)
    polished = dataclasses.replace(cert, Q=Q)
    other = verify(problem, polished, rbar_max=rmax, rate=rate)
    if other.passed and other.bounds.rate_bound >= report.bounds.rate_bound:
        return polished, other
    return cert, report


def _lqr_fallback(problem: Problem, sel: Selection, options: SynthesisOptions, beta: float,
                  trace: list, solves: int) -> SynthesisResult | None:
    """The best verified LQR-seeded certificate (core/lqr.py), when no SDP of the search gave one."""
    rate = options.rate if options.objective == "min_epsilon" else None
    found = lqr_certificates(problem, sel, beta * (1 - SCHUR_MARGIN), options.drift_fraction, rate, options.a1_range,
                             disturbance_at=_w_rate(options))
    if not found:
        return None
    value = {"max_rate": lambda f: f[3].bounds.rate_bound, "min_epsilon": lambda f: -f[2].epsilon,
             "max_disturbance": lambda f: f[2].w_bar}[options.objective]
    rho, cert, prob, report = max(found, key=value)
    statuses = ", ".join(sorted({s for _, _, s in trace}))
    report.notes.extend(sel.notes)
    report.notes.append(f"the SDP failed at every a1 ({statuses}): this certificate is seeded by LQR (weights "
                        f"CᵀC + δI and ρ = {rho:.3g}; M its Riccati solution, scaled), then verified; not an optimum")
    objective = {"max_rate": report.bounds.rate_bound, "min_epsilon": prob.epsilon,
                 "max_disturbance": prob.w_bar}[options.objective]
    return SynthesisResult(cert, prob, report, float(objective), sel, trace, solves)


def _label(options: SynthesisOptions) -> str:
    return {"max_rate": "‖dû/dt‖ bound", "min_epsilon": "ε", "max_disturbance": "w̄"}[options.objective]


def _check_domain_bounds(problem: Problem, sel: Selection) -> None:
    if not sel.pq_exact and problem.xhat_max is None:
        raise InputError("abstract_bounds.xhat_max: needed because r̄1 > 0 (A P − P Â + B Q = 0 has no solution "
                         "with C P = Ĉ), so r̄1‖x̂‖ enters the budget of Thm 4.2 (i)")
    if not sel.sr_exact and problem.uhat_max is None:
        raise InputError("abstract_bounds.uhat_max: needed because r̄2 > 0 (the Remark's system has no solution), "
                         "so r̄2‖û‖ enters the budget of Thm 4.2 (i)")


def _feedthrough_limits(problem: Problem, sel: Selection) -> tuple[float, float, float]:
    """(‖Q‖ cap, ‖R‖ cap, β): the SDP may not raise ‖Q‖, ‖R‖ above the particular solution's."""
    q = float(np.linalg.norm(sel.Q.base, 2))
    r = float(np.linalg.norm(sel.SR[1].base, 2))
    for value, bound, key, mat in ((q, problem.xhat_max, "xhat_max", "Q"), (r, problem.uhat_max, "uhat_max", "R")):
        if value > 0 and bound is None:
            raise InputError(f"abstract_bounds.{key}: needed because {mat} ≠ 0 enters the input bound "
                             "‖K e‖ + ‖Q x̂‖ + ‖R û‖ ≤ b (eq. input constraint)")
    beta = problem.input_bound - q * (problem.xhat_max or 0.0) - r * (problem.uhat_max or 0.0)
    return q, r, beta


def _param(aff: Affine, theta: cp.Variable | None) -> cp.Expression | np.ndarray:
    """X(θ) = X0 + Σ θ_i X_i as one matrix-vector product (a sum of many scaled matrices compiles slowly)."""
    if theta is None or not aff.basis:
        return aff.base
    basis = np.column_stack([B.reshape(-1, order="F") for B in aff.basis])
    return aff.base + cp.reshape(basis @ theta, aff.base.shape, order="F")


def _solve_at(problem: Problem, sel: Selection, a1: float, opt: SynthesisOptions, search: _Search) -> _Point:
    """One SDP at fixed a1 (with the W bounds in turn); value nan when no certificate verifies."""
    tried: list[_Point] = []
    untrusted: list[_Point] = []
    ladder = LADDER if opt.solver is None else ((WIDE, opt.solver.upper()), (TIGHT, opt.solver.upper()))
    for box, solver in ladder:
        search.solves += 1
        pt = _solve_in_box(problem, sel, a1, opt, box, solver, search.input_cone)
        if pt is None:                       # the bound was violated without its cone: solve with it
            search.input_cone = True
            search.solves += 1
            pt = _solve_in_box(problem, sel, a1, opt, box, solver, True)
        assert pt is not None
        if not np.isnan(pt.value) and pt.trusted:
            return pt
        (untrusted if not np.isnan(pt.value) else tried).append(pt)
    if untrusted:                            # verified, but no rung of the ladder trusted: reported, never followed
        return max(untrusted, key=lambda pt: _sign(opt) * pt.value)
    return _Point(a1, float("nan"), None, problem.epsilon, "; ".join(dict.fromkeys(pt.status for pt in tried)))


def _solve_in_box(problem: Problem, sel: Selection, a1: float, opt: SynthesisOptions,
                  box: tuple[float, float], solver: str, input_cone: bool) -> _Point | None:
    """The SDP at a1; None when it was solved without the input-bound cone and violates that bound."""
    c, a = problem.concrete, problem.abstract
    n, m, p, mr = c.n, c.m, c.p, a.m
    q_cap, r_cap, beta = _feedthrough_limits(problem, sel)
    if beta <= 0:
        return _Point(a1, float("nan"), None, problem.epsilon, "not solved: b used up by ‖Q x̂‖ + ‖R û‖")
    beta *= 1 - SCHUR_MARGIN
    Wn = cp.Variable((n, n), symmetric=True)
    Yn = cp.Variable((m, n))
    S_aff, R_aff = sel.SR
    th_sr = cp.Variable(len(S_aff.basis)) if S_aff.basis else None
    th_q = cp.Variable(len(sel.Q.basis)) if sel.Q.basis else None
    S, R, Q = _param(S_aff, th_sr), _param(R_aff, th_sr), _param(sel.Q, th_q)
    t = cp.Variable(nonneg=True) if opt.objective == "min_epsilon" else problem.epsilon ** 2
    half = opt.drift_fraction * a1 / 2          # the budget  r̄1 X + r̄2 U + r̄3 ρ ≤ half · ε
    floor = cp.Variable(nonneg=True)            # λmin(Wn) ≥ floor and tr Wn ≤ κ·floor: cond(M) ≤ κ
    cons = [
        c.A @ Wn + Wn @ c.A.T + c.B @ Yn + Yn.T @ c.B.T + a1 * (1 + LYAPUNOV_MARGIN) * Wn << -box[0] * t * np.eye(n),
        cp.trace(Wn) <= box[1] * t * n,
        c.C @ Wn @ c.C.T << t * (1 - SCHUR_MARGIN) * np.eye(p),
        Wn >> floor * np.eye(n),
        cp.trace(Wn) <= condition_bound(n) * floor,
    ]
    if input_cone:
        cons.append(cp.bmat([[beta ** 2 * np.eye(m), Yn], [Yn.T, Wn]]) >> 0)
    if th_sr is not None and any(np.any(B) for B in R_aff.basis):
        cons.append(cp.sigma_max(R) <= r_cap)
    if th_q is not None:
        cons.append(cp.sigma_max(Q) <= q_cap)

    def bounded_square(Z: cp.Expression | np.ndarray, k: int) -> cp.Variable:
        s = cp.Variable(nonneg=True)
        cons.append(cp.bmat([[s * np.eye(k), Z.T], [Z, Wn]]) >> 0)
        return s

    g = bounded_square(S, mr)                                   # ‖Mn^{1/2} S‖² ≤ g
    weights: list[float] = []
    squares: list[cp.Variable] = []
    dist = problem.disturbance              # declared when w̄ > 0, and always for max_disturbance
    if not sel.pq_exact:
        assert problem.xhat_max is not None, "_check_domain_bounds requires it"
        squares.append(bounded_square(cf.drift_residual_state(problem, sel.P, Q), a.n))
        weights.append(problem.xhat_max)
    if not sel.sr_exact:
        assert problem.uhat_max is not None, "_check_domain_bounds requires it"
        squares.append(bounded_square(cf.drift_residual_input(problem, sel.P, R, S), mr))
        weights.append(problem.uhat_max)
    if problem.w_bar > 0 and dist is not None:    # r̄_w w̄ = ε w̄ ‖Mn^{1/2} E‖ (docs/robustness.md)
        squares.append(bounded_square(dist.E, dist.n_w))
        weights.append(problem.w_bar)

    built: dict[tuple[int, ...], cp.Problem] = {}   # by the objects: a parametrised one is compiled once (DPP)

    def run(extra: list, objective: cp.Expression) -> str:
        key = (id(objective), *map(id, extra))      # (the problem keeps them alive: the ids stay theirs)
        if key not in built:
            built[key] = cp.Problem(cp.Minimize(objective), cons + extra)
        return solve_problem(built[key], solver)

    if opt.objective == "min_epsilon":
        rho = float(opt.required_rate)
        if squares:
            # Cauchy–Schwarz: (Σ w_i √s_i)² ≤ (Σ w_i)(Σ w_i s_i), a convex inner approximation of the budget.
            total = sum(weights) + rho
            extra = [sum(w * s for w, s in zip(weights, squares)) + rho * g <= half ** 2 / total]
        else:
            extra = [g <= (half / rho) ** 2]
        assert isinstance(t, cp.Variable), "t = ε² is min_epsilon's variable"
        status = run(extra, t)
    elif opt.objective == "max_disturbance":  # r̄1, r̄2, r̄3·rate fixed; sought: the weight w̄ of ‖Mn^{1/2} E‖²
        assert dist is not None, "synthesize declares one for max_disturbance"
        s_w = bounded_square(dist.E, dist.n_w)
        status, w_sdp = _bisect_weight(run, weights + [float(opt.required_rate)], squares + [g], s_w, half,
                                       "r̄1‖x̂‖ + r̄2‖û‖ + r̄3·rate")
    elif not squares:
        status = run([], g)
    else:
        status, rho_sdp = _bisect_weight(run, weights, squares, g, half, "r̄1‖x̂‖ + r̄2‖û‖ + r̄_w w̄")
    if not solved(status):
        return _Point(a1, float("nan"), None, problem.epsilon, status)
    if not input_cone and _input_gain(value_of(Yn), value_of(Wn)) > beta ** 2:
        return None
    eps = eps_sdp = float(np.sqrt(value_of(t))) if isinstance(t, cp.Variable) else problem.epsilon
    W = value_of(Wn) / eps ** 2
    M = np.linalg.inv((W + W.T) / 2)
    M = (M + M.T) / 2
    K = value_of(Yn) @ np.linalg.inv(value_of(Wn))
    M = cf.scaled_to_bounds(M, K, c.C, eps, beta / (1 - SCHUR_MARGIN))
    value = lambda X: X.value if isinstance(X, cp.Expression) else X  # noqa: E731
    if np.linalg.eigvalsh(M).min() <= 0:
        return _Point(a1, float("nan"), None, eps, f"{status} but M = (Wn/ε²)⁻¹ is not positive definite")
    # Certify the decay rate (M, K) really has (solver tolerances in W-coordinates can eat the margin once
    # mapped to M), less SAMPLED_ROOM, and at most the a1·(1 + margin) the LMI was solved at: the held loop
    # contracts at the real rate, so that room is what a zero-order-hold step may spend (docs/sampled_data.md);
    # at the full budget none would be left.
    a1_real = (1 - SAMPLED_ROOM) * cf.largest_decay_rate(c, M, K)
    a1 = min(a1 * (1 + LYAPUNOV_MARGIN), a1_real)
    if a1 <= 0:
        return _Point(a1, float("nan"), None, eps, f"{status} but (M, K) is not a Lyapunov pair")
    cert = Certificate(M, K, a1, sel.P, np.asarray(value(Q)), np.asarray(value(R)), np.asarray(value(S)))
    if not (cf.rbar1(problem, cert) or cf.rbar2(problem, cert) or cf.rbar3(cert)):
        # r̄ = 0: every rate is admissible at any a1, and the a1 searched for says nothing of (M, K); certify
        # the decay rate it has (the lowest a1 of the range would otherwise stick, however fast it decays)
        cert = dataclasses.replace(cert, a1=a1_real)
        a1 = a1_real
    if opt.objective == "min_epsilon":     # (0 when r̄1 = r̄2 = r̄3 = 0: keep the SDP's ε, any ε > 0 would do)
        eps = min(eps, cf.least_epsilon(problem, cert, float(opt.required_rate), opt.drift_fraction)) or eps
    prob = problem.with_epsilon(eps)
    rmax = cf.drift_budget(a1, eps, opt.drift_fraction)
    rate = _w_rate(opt)
    if rate is not None:                 # the largest w̄ this certificate tolerates at (just above) the rate
        w = Relation(prob, cert, rmax).tolerated_disturbance(rate)
        if not (np.isfinite(w) and w > 0):
            return _Point(a1, float("nan"), cert, eps, f"{status} but r̄1‖x̂‖ + r̄2‖û‖ + r̄3·rate use up r̄max")
        prob = prob.with_disturbance_bound(w)
    rep = verify(prob, cert, rbar_max=rmax, rate=rate)
    if not rep.passed or (rate is not None and not rep.bounds.rate_bound >= rate):
        failed = ", ".join(c.name for c in rep.checks if c.in_verdict and not c.passed) or "the rate"
        return _Point(a1, float("nan"), cert, eps, f"{status} but re-verification failed ({failed})")
    val = {"max_rate": rep.bounds.rate_bound, "min_epsilon": eps, "max_disturbance": prob.w_bar}[opt.objective]
    # The SDP's own value of the objective: the verified one must agree with it (up to the exact
    # r̄1, r̄2, r̄_w where the SDP bounds them by Cauchy–Schwarz, which can only be better).
    if opt.objective == "min_epsilon":
        claim, worse, better = eps_sdp, val > eps_sdp * (1 + TRUST_RTOL), False
    elif opt.objective == "max_disturbance":
        claim = w_sdp
        worse, better = val < claim * (1 - TRUST_RTOL), False
    elif squares:
        claim = rho_sdp
        worse, better = val < claim * (1 - TRUST_RTOL), False
    else:
        claim = half / math.sqrt(value_of(g)) if value_of(g) > 0 else math.inf
        worse, better = val < claim * (1 - TRUST_RTOL), val > claim * (1 + TRUST_RTOL) and math.isfinite(val)
    if status.endswith(":" + cp.OPTIMAL) and not (worse or better):
        plain = opt.objective == "max_rate" and not squares and box == WIDE   # claim = a1ε/(2√g), same bounds
        return _Point(a1, float(val), cert, eps, status, anchor=claim if plain else None)
    why = ("solver inaccurate" if not status.endswith(":" + cp.OPTIMAL)
           else f"verified {val:.5g}, SDP {claim:.5g}")
    return _Point(a1, float(val), cert, eps, f"{status} (untrusted: {why})", trusted=False)


def condition_bound(n: int) -> float:
    """The largest cond(M) the SDP admits: verify refuses cond(D M D) > COND_MAX_PER_N / n (its checks would
    not resolve η), and cond(D M D) ≤ n cond(M) for D = diag(M)^{-1/2} (van der Sluis), so cond(M) ≤ that / n."""
    return COND_MAX_PER_N / n ** 2


def _input_gain(Yn: np.ndarray, Wn: np.ndarray) -> float:
    """λmax(Yn Wn⁻¹ Ynᵀ) = ε² λmax(K M⁻¹ Kᵀ): the square of the input bound's left side."""
    try:
        L = np.linalg.cholesky((Wn + Wn.T) / 2)
    except np.linalg.LinAlgError:            # not positive definite: rejected later in any case
        return 0.0
    Z = np.linalg.solve(L, Yn.T)
    return float(np.linalg.eigvalsh(Z.T @ Z).max()) if Z.size else 0.0


def _bisect_weight(run: Callable[[list, cp.Expression], str], weights: list[float], squares: list[cp.Variable],
                   g: cp.Variable, half: float, fixed: str, iters: int = 24) -> tuple[str, float]:
    """Largest weight ρ of the square g with (Σw + ρ)(Σ w_i s_i + ρ g) ≤ half² feasible, the fixed terms w_i s_i
    given: (status, ρ). max_rate when r̄1, r̄2 or r̄_w w̄ > 0 (g of r̄3, ρ the rate); max_disturbance (g of r̄_w,
    ρ = w̄, the rate's term fixed)."""
    base = cast(cp.Expression, sum(w * s for w, s in zip(weights, squares)))     # (squares is never empty)
    status = run([], base)
    if not solved(status) or (sum(weights)) * value_of(base) > half ** 2:
        return f"infeasible:{fixed} alone exceed the budget", 0.0
    rho = cp.Parameter(nonneg=True)
    probe = base + rho * g                  # one problem for every ρ tried

    def fits(value: float) -> bool:
        rho.value = value
        return solved(run([], probe)) and (sum(weights) + value) * (value_of(base) + value * value_of(g)) <= half ** 2

    lo, hi = 0.0, 1.0
    while hi < 1e9 and fits(hi):
        lo, hi = hi, hi * 4
    for _ in range(iters):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return run([(sum(weights) + lo) * (base + lo * g) <= half ** 2], base + lo * g), lo


def _refine(score: Callable[[float], float], grid: list[float], budget: int) -> None:
    """Bracket search on log a1 around every local maximum of the grid within A1_NEAR of the best.

    Each bracket (l, c, r) keeps score(c) ≥ score(l), score(r); every step refines the widest bracket
    whose centre is still near the best value seen, so that a second peak of the grid is refined too
    and one that falls behind is dropped. A step is a parabolic one (`_vertex`) where the three values
    lie within a factor 2 of each other, alternating with bisection; otherwise a bisection
    (`_bisect_right`: the cliff's half, else the larger one). The objective has cliffs: where the W
    bound stops holding the optimum it collapses by orders of magnitude within a few percent of a1, with
    the best a1 at the cliff's edge; bisection halves the distance to it at every step, a parabola would
    not.
    `score` is cached by the caller; −inf marks an a1 without certificate.
    """
    z = [math.log(a) for a in grid]
    f = [score(a) for a in grid]
    best = max(f)
    if budget <= 0 or not np.isfinite(best):        # +inf: nothing beats an unbounded rate
        return
    # [l, c, r, f(l), f(c), f(r), last step parabolic]
    brackets = []
    for i in range(len(z)):
        lo, hi = max(i - 1, 0), min(i + 1, len(z) - 1)
        if f[i] > -np.inf and f[i] >= f[lo] and f[i] >= f[hi]:
            brackets.append([z[lo], z[i], z[hi], f[lo], f[i], f[hi], False])
    for _ in range(budget):
        near = [b for b in brackets if b[4] >= best - A1_NEAR * abs(best)]
        b = max(near, key=lambda b: max(b[1] - b[0], b[2] - b[1]))
        zl, zc, zr, fl, fc, fr, was_parabolic = b
        if max(zc - zl, zr - zc) < A1_XATOL:
            return
        x = None if was_parabolic else _vertex(zl, zc, zr, fl, fc, fr)
        parabolic = x is not None
        if x is None:
            x = (zc + zr) / 2 if _bisect_right(zl, zc, zr, fl, fc, fr) else (zl + zc) / 2
        fx = score(math.exp(x))
        best = max(best, fx)
        if x > zc:
            b[:] = [zc, x, zr, fc, fx, fr] if fx > fc else [zl, zc, x, fl, fc, fx]
        else:
            b[:] = [zl, x, zc, fl, fx, fc] if fx > fc else [x, zc, zr, fx, fc, fr]
        b.append(parabolic)


def _edge(score: Callable[[float], float], evaluated: list[float], a_best: float, side: int, rtol: float
          ) -> float:
    """The farthest a1 on one side of a_best (side −1: below, +1: above) whose score is within rtol of
    score(a_best), contiguously, bracketed to A1_XATOL on log a1 by bisection. `score` is cached, −inf where
    no trusted certificate is: such a1 are stepped over while the evaluated points are walked (up to a
    trusted value outside), and count as outside in the bisection. At the end of the range the edge stays."""
    best = score(a_best)
    inside = lambda f: f >= best - rtol * abs(best)  # noqa: E731
    ahead = sorted((a for a in evaluated if (a - a_best) * side > 0), key=lambda a: abs(math.log(a / a_best)))
    a_in = a_best
    for a in ahead:
        f = score(a)
        if np.isfinite(f) and not inside(f):
            break
        if np.isfinite(f):
            a_in = a
    beyond = [a for a in ahead if (a - a_in) * side > 0]
    a_out = min(beyond, key=lambda a: abs(math.log(a / a_in))) if beyond else None
    while a_out is not None and abs(math.log(a_out / a_in)) > A1_XATOL:
        mid = math.sqrt(a_in * a_out)
        if inside(score(mid)):
            a_in = mid
        else:
            a_out = mid
    return a_in


def _bisect_right(zl: float, zc: float, zr: float, fl: float, fc: float, fr: float) -> bool:
    """Whether to bisect the right half of the bracket. At a cliff (one end below the centre by a factor
    A1_CLIFF or without certificate, the other not) the cliff's half, where the best a1 lies at the edge,
    while it is wider than A1_XATOL; otherwise the larger half, on a tie the one with the higher end."""
    steep = [not np.isfinite(v) or A1_CLIFF * abs(v) < abs(fc) or A1_CLIFF * abs(fc) < abs(v) for v in (fl, fr)]
    if steep[0] != steep[1] and (zr - zc if steep[1] else zc - zl) >= A1_XATOL:
        return steep[1]
    return zr - zc > zc - zl or (zr - zc == zc - zl and fr >= fl)


def _vertex(zl: float, zc: float, zr: float, fl: float, fc: float, fr: float) -> float | None:
    """The vertex of the parabola through the bracket's three points, kept ≥ 5 % of the bracket (and
    A1_XATOL) from them; None where the values are not within a factor 2 (a cliff or an infeasible end)."""
    vals = [abs(v) for v in (fl, fc, fr)]
    if not all(np.isfinite(vals)) or max(vals) > 2 * min(vals) or zl == zc or zc == zr:
        return None
    num = (zc - zl) ** 2 * (fc - fr) - (zc - zr) ** 2 * (fc - fl)
    den = (zc - zl) * (fc - fr) - (zc - zr) * (fc - fl)
    if den == 0:
        return None
    x = zc - 0.5 * num / den
    gap = max(A1_XATOL, 0.05 * (zr - zl))
    if not zl + gap <= x <= zr - gap:
        return None
    if abs(x - zc) < gap:
        x = zc + gap if zr - zc > zc - zl else zc - gap
    return x
