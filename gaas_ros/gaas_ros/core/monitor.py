"""The per-step relation check: one class for the interface node and for the offline simulation.

At each step t_k the monitor gets the samples x_k, x̂_k, û_k = û(t_k⁺), the interval's worst case
(rollout.IntervalBound: sup ‖dû/dt‖, sup ‖x̂‖, sup ‖û‖ over (t_{k−1}, t_k]) and the declared jumps of
û in (t_{k−1}, t_k]. It computes u_k = u_g (saturated at b if asked), V_g, ‖y − ŷ‖ and r̄, checks
every jump a-priori (Cor. 4.3 with ω propagated from the last jump, at the run's jump fraction f,
core/jumps.py) and measured (V_g(τ⁻) + ‖M^{1/2}Sδ‖ ≤ ε, x(τ) from the exact ZOH solution under the held
u_{k−1}), detects a change
of û that the declared jumps and the interval's rate cannot explain (an undeclared jump, checked as a
jump at t_k), and keeps the counters. Because `gaas simulate` and the interface node both call it,
live and offline report the same counts by construction (docs/monitor.md).

With a declared disturbance (x' = A x + B u + E w, ‖w‖ ≤ w̄) r̄ is judged against what w leaves of r̄max,
r̄ ≤ r̄max − r̄_w w̄ (Relation.budget), and each step x_{k−1} → x_k under the held u_{k−1} is
tested against the assumption: ‖M^{1/2} r_k‖ ≤ β(h) w̄ + noise term (disturbance.ResidualTest,
docs/robustness.md, (R5)). A step beyond it proves ‖w‖ > w̄: from its t_k on the guarantee is void.

The jump fraction f: under the zero-order hold (offline sampled mode, the interface node in lockstep and
realtime) a jump passes only if ‖M^{1/2}Sδ‖ ≤ f (ε − ω_f(τ⁻)), f the fraction the step h is certified for
(core/governor.jump_fraction: the run's one fraction, also the governor's and the launcher's step check);
offline continuous mode applies u = u_g at every instant and keeps the Corollary's f = 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable

import numpy as np

from . import certificate as cf
from .disturbance import ResidualTest
from .jumps import CONTINUOUS, JumpCheck, JumpMonitor, checked_fraction
from .relation import Relation
from .rollout import IntervalBound, Jump
from .systems import zoh



class Level(Enum):
    """How much a finding of the monitor weighs: WARN (the check is weaker than it should be) or ERROR
    (the relation or the assumption is broken)."""

    WARN = "warn"
    ERROR = "error"


@dataclass(frozen=True)
class Finding:
    """One thing a step found, at its level."""

    level: Level
    text: str


COUNTERS = ("steps", "jumps", "jumps_failed", "jumps_measured_failed", "jumps_literal_passed", "rbar_violations",
            "rbar_unbounded", "saturated", "undeclared_jumps")
RBAR_TOL = 1e-9          # relative: r̄ > r̄max (1 + RBAR_TOL) + 1e-15 is a violation (rounding of the norms)
UNDECLARED_TOL = 1e-6    # relative: ‖Δû − Σδ‖ > h sup‖dû/dt‖ (1 + UNDECLARED_TOL) + rounding is an undeclared jump


def undeclared_limit(allowed, uhat_norm):
    """The largest ‖Δû − Σδ‖ that h·sup‖dû/dt‖ = `allowed` explains, with the rounding of the norms (arrays too)."""
    return allowed * (1 + UNDECLARED_TOL) + 1e-12 * np.maximum(1.0, uhat_norm)


def _norm(v: np.ndarray) -> float:
    """‖v‖ of one small vector (np.linalg.norm's dispatch costs more than the sum here)."""
    return math.sqrt(float(v @ v))


@dataclass
class StepReport:
    """What one step found: the input to apply and the values to publish, with the findings."""

    t: float
    u: np.ndarray
    clipped: bool
    V: float
    output_error: float
    rbar: float
    findings: list[Finding] = field(default_factory=list)


@dataclass(frozen=True)
class AssumptionStep:
    """The assumption test of step k (x_{k−1} → x_k): ‖M^{1/2} r_k‖ against β(h) w̄ + noise term, and the
    realized mismatch, the smallest w̄ consistent with r_k (docs/robustness.md, (R5))."""

    step: int            # k, the index of the sample t_k that ends the step
    t: float             # t_k
    residual: float      # ‖M^{1/2} r_k‖
    bound: float         # β(h) w̄ + noise term
    mismatch: float      # smallest w̄ consistent with r_k
    exceeded: bool       # r_k proves ‖w‖ > w̄

    @property
    def text(self) -> str:
        """A one-line diagnostic naming the step and both numbers."""
        rel, what = (">", "‖w‖ > w̄ proven") if self.exceeded else ("≤", "consistent with ‖w‖ ≤ w̄")
        return (f"step {self.step} (t = {self.t:.9g}): ‖M^½r_k‖ = {self.residual:.6g} {rel} β(h)w̄ + noise = "
                f"{self.bound:.6g}, {what} (realized mismatch {self.mismatch:.6g})")


def mismatch_count(summary: dict[str, object]) -> str:
    """The steps beyond w̄ of a run's summary as `gaas simulate` and `gaas launch` print them: 'N (first at t = …)'."""
    first = summary["mismatch_first_t"]
    return f"{summary['mismatch_steps']}" + ("" if first is None else f" (first at t = {first:.6g})")


def violations(eps: float, max_V: float, max_output_error: float, jumps_failed: int, rbar_violations: int,
               max_input: float = 0.0, input_bound: float = np.inf, void_from: float | None = None) -> list[str]:
    """What a run's figures report against the guarantee (Thm 4.2: V_g, ‖y − ŷ‖ ≤ ε, r̄ ≤ r̄max; Cor. 4.3;
    ‖u‖ ≤ b; `void_from`: the t_k of the first step that proved ‖w‖ > w̄), empty when it holds: the one verdict
    of `gaas simulate` and `gaas launch --fail-on-violation`."""
    out = []
    if void_from is not None:
        out.append(f"guarantee void from t = {void_from:.9g}: ‖w‖ > w̄ proven by the residual test "
                   "(docs/robustness.md, (R5))")
    if max_V > eps or max_output_error > eps:
        out.append(f"ε = {eps:g} exceeded (max V_g {max_V:.9g}, max ‖y − ŷ‖ {max_output_error:.9g})")
    if jumps_failed:
        out.append(f"{jumps_failed} jumps failed Cor. 4.3")
    if rbar_violations:
        out.append(f"r̄ > r̄max at {rbar_violations} steps")
    if max_input > input_bound * (1 + 1e-12):
        out.append(f"‖u‖ = {max_input:.6g} > b = {input_bound:g}")
    return out


class RelationMonitor:
    """Stateful per-step check of the relation; `step` once per sample, in time order."""

    def __init__(self, relation: Relation, step: float, saturate: bool = True,
                 jump_fraction: float = CONTINUOUS, record_assumption: bool = False) -> None:
        self.relation = relation
        self.problem, self.cert, self.rmax = relation.problem, relation.cert, relation.rbar_max
        self.h, self.saturate = float(step), saturate
        self.fraction = checked_fraction(jump_fraction)    # f of the a-priori jump check (core/jumps.py)
        self.eps, self.b = self.problem.epsilon, self.problem.input_bound
        self.dist = self.problem.disturbance
        self.budget = relation.budget                             # r̄max − r̄_w w̄ (= r̄max without a disturbance)
        self.rbar_limit = self.budget * (1 + RBAR_TOL) + 1e-15    # r̄ above this is a violation
        self.tests: dict[tuple[float, bytes], ResidualTest] = {}  # per (step length, A): the residual test
        self.mismatch_steps = 0
        self.max_mismatch = 0.0
        self.first_mismatch: AssumptionStep | None = None
        self.last: AssumptionStep | None = None
        self.assumption_steps = 0
        self.assumption: list[AssumptionStep] | None = [] if record_assumption else None   # every tested step
        self.jumps: JumpMonitor | None = None
        self.prev: tuple[float, np.ndarray, np.ndarray, np.ndarray] | None = None     # t, x, u, û of the last step
        self.count = dict.fromkeys(COUNTERS, 0)
        self.max_V = self.max_output_error = 0.0
        self.min_margin = np.inf

    # --- state ----------------------------------------------------------------------------------
    @property
    def started(self) -> bool:
        return self.jumps is not None

    def start(self, t0: float, v0: float) -> None:
        """ω starts from V_g(t0) = v0 (Cor. 4.3)."""
        self.jumps = JumpMonitor(self.cert, self.eps, self.rmax, t0, v0, self.fraction)

    @property
    def checks(self) -> list[JumpCheck]:
        return self.jumps.checks if self.jumps is not None else []

    def x_at(self, tau: float) -> np.ndarray:
        """x(τ) for τ in (t_{k−1}, t_k] under the held u_{k−1}: the exact ZOH solution, as the plant integrates."""
        assert self.prev is not None, "x_at needs a step before"
        t, x, u, _ = self.prev
        Phi, Gam = zoh(self.problem.concrete.A, self.problem.concrete.B, tau - t)
        return Phi @ x + Gam @ u

    # --- the parts of a step ----------------------------------------------------------------------
    def input(self, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray) -> tuple[np.ndarray, bool]:
        """u_g (eq. linear explicit interface function), radially saturated at b if the monitor saturates."""
        u = cf.interface_input(self.cert, x, xhat, uhat)
        return cf.saturate(u, self.b) if self.saturate else (u, False)

    def check_jumps(self, jumps: list[Jump], x_at: Callable[[float], np.ndarray] | None) -> list[Finding]:
        """Every jump a-priori and, when x(τ) is known (`x_at`), measured."""
        out: list[Finding] = []
        for tau, um, up, xh in jumps:
            assert self.jumps is not None, "start() comes before the first jump"
            vm = vp = None
            if x_at is not None:
                x = x_at(tau)
                vm = cf.simulation_function(self.cert, x, xh, um)
                vp = cf.simulation_function(self.cert, x, xh, up)
            out += self._judge(self.jumps.check(tau, up - um, vm, vp))
        return out

    def rbar(self, bound: IntervalBound) -> float:
        """r̄ = r̄1 sup‖x̂‖ + r̄2 sup‖û‖ + r̄3 sup‖dû/dt‖ ≥ sup r̄(x̂, û, dû/dt) over the interval (Thm 4.2 (i));
        a term whose coefficient is 0 is 0 even when its sup is not bounded."""
        return float(self._rbar(bound.xhat, bound.uhat, bound.rate))

    def _rbar(self, xhat_sup, uhat_sup, rate_sup):
        """r̄ on the interval's sups, which may be arrays (one per row)."""
        return self.relation.rbar(xhat_sup, uhat_sup, rate_sup)

    def samples(self, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, rbar: np.ndarray, clipped: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, list[Finding]]:
        """V_g, ‖y − ŷ‖ for samples as rows, and the counters and findings of r̄, saturation and ε."""
        V = np.atleast_1d(cf.simulation_function(self.cert, x, xhat, uhat))
        err = np.linalg.norm(x @ self.problem.concrete.C.T - xhat @ self.problem.abstract.C.T, axis=1)
        finite = np.isfinite(rbar)
        over = finite & (rbar > self.rbar_limit)
        return V, err, self._tally(int(V.size), int((~finite).sum()), int(over.sum()), int(np.sum(clipped)),
                                   float(rbar[over].max()) if over.any() else 0.0, float(V.max()), float(err.max()))

    def _tally(self, steps: int, unbounded: int, over: int, saturated: int, worst_rbar: float, V: float, err: float
               ) -> list[Finding]:
        """Count `steps` samples (`unbounded` r̄ not bounded, `over` r̄ > r̄max up to `worst_rbar`, `saturated`,
        largest V_g and ‖y − ŷ‖) and say what they found."""
        c = self.count
        c["steps"] += steps
        c["rbar_unbounded"] += unbounded
        c["rbar_violations"] += over
        c["saturated"] += saturated
        out: list[Finding] = []
        if unbounded:
            out.append(Finding(Level.WARN, "the planner cannot bound ‖dû/dt‖ (or ‖x̂‖, ‖û‖) over the interval: "
                                           "r̄ ≤ r̄max is not checked between samples"))
        if over:
            limit = (f"r̄max = {self.rmax:.6g}" if self.dist is None else
                     f"r̄max − r̄_w w̄ = {self.budget:.6g}")
            out.append(Finding(Level.ERROR, f"r̄(x̂, û, dû/dt) = {worst_rbar:.6g} > {limit} over the interval "
                                            "(Thm 4.2 (i))"))
        if saturated:
            out.append(Finding(Level.WARN, f"u_g saturated at b = {self.b:g}"))
        if V > self.eps:
            out.append(Finding(Level.ERROR, f"V_g = {V:.6g} > ε = {self.eps:g}"))
        self.max_V = max(self.max_V, V)
        self.max_output_error = max(self.max_output_error, err)
        self.min_margin = min(self.min_margin, self.eps - V)
        return out

    # --- one step -------------------------------------------------------------------------------
    def step(self, t: float, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, rate: np.ndarray,
             bound: IntervalBound | None, jumps: list[Jump] | None,
             u: tuple[np.ndarray, bool] | None = None) -> StepReport:
        """Step k. `bound` None: the degenerate interval of t_k⁺ (the first step). `jumps` None: the jumps were
        checked as they came (realtime) and consecutive samples are not compared (nor tested against ‖w‖ ≤ w̄:
        the hold between them is not known). `u`: (u_k, clipped) if the caller computed it already with `input`.
        With a declared disturbance, x_{k−1} → x_k under the held u_{k−1} is tested first (`assume`)."""
        findings: list[Finding] = []
        if not self.started:
            self.start(t, cf.simulation_function(self.cert, x, xhat, uhat))
        if bound is None:
            bound = IntervalBound.at(xhat, uhat, rate)
        if jumps is not None and self.prev is not None:
            findings += self.check_jumps(jumps, self.x_at)
            findings += self._undeclared(t, x, xhat, uhat, bound, jumps)
            if self.dist is not None:
                findings += self.assume(t, x)
        u_k, clipped = self.input(x, xhat, uhat) if u is None else u
        rb = self.rbar(bound)
        V = cf.simulation_function(self.cert, x, xhat, uhat)
        err = _norm(self.problem.concrete.C @ x - self.problem.abstract.C @ xhat)
        over = math.isfinite(rb) and rb > self.rbar_limit
        findings += self._tally(1, int(not math.isfinite(rb)), int(over), int(clipped), rb, V, err)
        self.prev = (float(t), np.asarray(x, dtype=float), u_k, np.asarray(uhat, dtype=float))
        return StepReport(float(t), u_k, bool(clipped), V, err, rb, findings)

    def block(self, t: np.ndarray, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, sups: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """Steps without declared jumps as rows, at once (offline sampled mode's blocks): what `step` gives
        for each row in turn, as (u, V_g, ‖y − ŷ‖, r̄) rows. `sups` columns: sup ‖dû/dt‖, ‖x̂‖, ‖û‖ of each
        row's interval (rollout.segment_sups). None, and nothing counted, where a row needs `step`'s own
        path: u_g clipped, or a change of û that the interval's rate cannot explain (an undeclared jump)."""
        if self.prev is None:
            return None
        u = cf.interface_input(self.cert, x, xhat, uhat)
        if self.saturate and np.any(np.linalg.norm(u, axis=1) > self.b):
            return None
        t_prev = np.concatenate([[self.prev[0]], t[:-1]])
        residual = np.linalg.norm(uhat - np.vstack([self.prev[3], uhat[:-1]]), axis=1)      # as _undeclared, no δ
        allowed = (t - t_prev) * sups[:, 0]
        if np.any(residual > undeclared_limit(allowed, np.linalg.norm(uhat, axis=1))):
            return None
        rb = self._rbar(sups[:, 1], sups[:, 2], sups[:, 0])
        if self.dist is not None:                          # row i: x_{i−1} → x_i under the held u_{i−1}
            x0, u0 = np.vstack([self.prev[1], x[:-1]]), np.vstack([self.prev[2], u[:-1]])
            for i in range(len(t)):
                h = float(t[i] - (t[i - 1] if i else self.prev[0]))
                self.assume(float(t[i]), x[i], (h, x0[i], u0[i]), self.count["steps"] + i)
        V, err, _ = self.samples(x, xhat, uhat, rb, np.zeros(len(t), dtype=bool))
        self.prev = (float(t[-1]), np.asarray(x[-1], dtype=float), u[-1], np.asarray(uhat[-1], dtype=float))
        return u, V, err, rb

    # --- the assumption ‖w‖ ≤ w̄ (docs/robustness.md, (R5)) ----------------------------------------
    def residual_test(self, h: float, A: np.ndarray | None = None) -> ResidualTest:
        """The test of a step of length h (built once per length; the nominal step h for lengths within 1e-9 of
        it). `A`: the closed loop's x-block when u is not held (offline continuous mode), else the plant's A."""
        c = self.problem.concrete
        A = c.A if A is None else A
        if abs(h - self.h) <= 1e-9 * self.h:
            h = self.h
        key = (h, A.tobytes())
        if key not in self.tests:
            assert self.dist is not None, "only a declared disturbance is tested"
            if len(self.tests) > 256:
                self.tests.clear()
            self.tests[key] = ResidualTest.build(A, c.B, self.cert.M, self.dist, h)
        return self.tests[key]

    def assume(self, t: float, x: np.ndarray, held: tuple[float, np.ndarray, np.ndarray] | None = None,
               step: int | None = None) -> list[Finding]:
        """Test the step to (t, x) from `held` = (h, x_{k−1}, u_{k−1}) (default: the last step's t, x, u) under
        the plant's ZOH; `step`: k (default: the sample about to be counted)."""
        if held is None:
            assert self.prev is not None, "the default `held` is the last step's"
            t_prev, x0, u0, _ = self.prev
            held = (t - t_prev, x0, u0)
        h, x0, u0 = held
        test = self.residual_test(h)
        held_x, held_u = test.Phi @ x0, test.Gamma @ u0
        return self.judge_residual(t, x, held_x + held_u, test, step, lambda: test.rounding(x, held_x, held_u))

    def judge_residual(self, t: float, x: np.ndarray, predicted: np.ndarray, test: ResidualTest,
                       step: int | None = None, rounding: Callable[[], float] | None = None) -> list[Finding]:
        """Count the step to (t, x) whose w = 0 prediction is `predicted`: r_k = x − predicted (docs/robustness.md,
        (R5)); the first step beyond the bound is an ERROR finding, later ones are counted. `rounding`: what
        floating point may leave in ‖M^{1/2} r_k‖ (default `test.rounding(x, predicted)`), computed only for a
        residual beyond the bound."""
        residual = _norm(test.Mh @ (x - predicted))
        if rounding is None:
            rounding = lambda: test.rounding(x, predicted)  # noqa: E731
        exceeded = test.exceeded(residual) and test.exceeded(residual, rounding())
        k = self.count["steps"] if step is None else step
        a = AssumptionStep(k, float(t), residual, test.bound, test.mismatch(residual), exceeded)
        self.last = a
        self.assumption_steps += 1
        if self.assumption is not None:
            self.assumption.append(a)
        self.max_mismatch = max(self.max_mismatch, a.mismatch)
        if not exceeded:
            return []
        self.mismatch_steps += 1
        if self.first_mismatch is not None:
            return []
        self.first_mismatch = a
        assert self.dist is not None, "a residual test is of a declared disturbance"
        return [Finding(Level.ERROR, f"mismatch beyond w̄ = {self.dist.bound:g} at {a.text}: the guarantee is void "
                                     f"from t = {a.t:.9g} (docs/robustness.md, (R5))")]

    def last_assumption(self) -> AssumptionStep | None:
        """The last tested step (mismatch, exceeded, `.text`), for a node to publish; None before one."""
        return self.last

    @property
    def void_from(self) -> float | None:
        """t_k of the first step that proved ‖w‖ > w̄ (None: none did)."""
        return self.first_mismatch.t if self.first_mismatch is not None else None

    def _undeclared(self, t: float, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray, bound: IntervalBound,
                    jumps: list[Jump]) -> list[Finding]:
        """û_k − û_{k−1} − Σδ = ∫ dû/dt over the interval, so its norm is at most (t_k − t_{k−1}) sup‖dû/dt‖;
        anything more is a jump nobody declared, checked as a jump at t_k."""
        assert self.prev is not None, "called from the second step on"
        t_prev, _, _, uhat_prev = self.prev
        residual = uhat - uhat_prev
        for _, um, up, _ in jumps:
            residual = residual - (up - um)
        allowed = (t - t_prev) * bound.rate
        size = _norm(residual)
        if not size > undeclared_limit(allowed, _norm(uhat)):
            return []
        self.count["undeclared_jumps"] += 1
        vm = cf.simulation_function(self.cert, x, xhat, uhat - residual)
        vp = cf.simulation_function(self.cert, x, xhat, uhat)
        found = Finding(Level.WARN, f"undeclared jump of û at t = {t:.9g}: ‖Δû − Σδ‖ = {size:.6g} exceeds "
                                    f"h·sup‖dû/dt‖ = {allowed:.6g}")
        assert self.jumps is not None, "step() starts it"
        return [found] + self._judge(self.jumps.check(t, residual, vm, vp))

    def _judge(self, j: JumpCheck) -> list[Finding]:
        self.count["jumps"] += 1
        self.count["jumps_literal_passed"] += j.literal_ok
        out: list[Finding] = []
        if not j.apriori_ok:
            self.count["jumps_failed"] += 1
            out.append(Finding(Level.ERROR, self._failed_text(j)))
        if j.measured_ok is False:
            assert j.v_minus is not None, "measured_ok is None when V_g(τ⁻) is not measured"
            self.count["jumps_measured_failed"] += 1
            out.append(Finding(Level.ERROR, f"jump at τ = {j.t:.9g}: V_g(τ⁻) + ‖M^½Sδ‖ = "
                                            f"{j.v_minus + j.size:.6g} > ε = {self.eps:g}"))
        return out

    def _failed_text(self, j: JumpCheck) -> str:
        """Why a jump failed the a-priori check; below f = 1 with the fraction and what it stands for."""
        if j.fraction == CONTINUOUS:
            return (f"jump at τ = {j.t:.9g} violates Cor. 4.3 (ω propagated): ‖M^½Sδ‖ = {j.size:.6g} "
                    f"> ε − ω(τ⁻) = {j.allowance:.6g}")
        room = self.eps - j.omega                                   # the Corollary's allowance ε − ω(τ⁻)
        share = j.size / room if room > 0 else np.inf
        return (f"jump at τ = {j.t:.9g} violates Cor. 4.3 at jump fraction f = {j.fraction:.6g} (ω propagated with "
                f"S/f): ‖M^½Sδ‖ = {j.size:.6g} is {share:.3g} of the Corollary's allowance ε − ω(τ⁻) = {room:.6g}, "
                f"more than f (ε − ω(τ⁻)) = {j.allowance:.6g}; the zero-order hold at h = {self.h:g} s is covered only "
                "for jumps using up to f of it (the sampled-data certificate, docs/sampled_data.md §1)")

    def summary(self) -> dict[str, object]:
        """The counters, max V_g, max ‖y − ŷ‖, min ε − V_g (None before the first step) and the jump fraction;
        with a declared disturbance also the assumption test's figures and the verdict."""
        out: dict[str, object] = {
            **self.count, "max_V": self.max_V, "max_output_error": self.max_output_error,
            "min_margin": float(self.min_margin) if np.isfinite(self.min_margin) else None,
            "jump_fraction": self.fraction}
        return out if self.dist is None else {**out, **self.disturbance_summary()}

    def disturbance_summary(self) -> dict[str, object]:
        """w̄, r̄max − r̄_w w̄, the steps beyond w̄ (the first's step and t), the largest realized mismatch and the
        verdict: "void from t = …" from the first step beyond w̄ on."""
        first = self.first_mismatch
        assert self.dist is not None, "only with a declared disturbance"
        if first is not None:
            verdict = f"guarantee void from t = {first.t:.9g} (‖w‖ > w̄ proven at step {first.step})"
        elif self.max_V <= self.eps and self.max_output_error <= self.eps:
            verdict = "within ε"
        else:
            verdict = "ε exceeded"
        return {"w_bar": self.dist.bound, "signal_budget": self.budget, "assumption_steps": self.assumption_steps,
                "mismatch_steps": self.mismatch_steps, "mismatch_first_step": None if first is None else first.step,
                "mismatch_first_t": None if first is None else first.t, "max_mismatch": self.max_mismatch,
                "verdict": verdict}
