"""The jump and rate governor: the abstract planner never makes a jump of û that Cor. 4.3 rejects.

The abstract controller states an intent û_int(t, x̂); the planner applies û = û_int − d, where d is
the part of the controller's jumps the certificate did not admit yet (d = 0 when nothing is
withheld). At a jump of the intent at τ the wanted jump of û is δ = û_int(τ⁺) − û(τ⁻) (it includes
the withheld d); the governor applies the largest admissible part α δ, α = min(1, (ε − ω(τ⁻)) /
‖M^{1/2} S δ‖) (Cor. 4.3 with ω propagated from the last jump, core/jumps.py), and withholds the rest.

* `clip`: the rest stays withheld until the controller jumps again (û = û_int − d meanwhile).
* `spread`: at every planner step t_k the rest is released by the largest admissible jump at t_k,
  then over [t_k, t_{k+1}] by a ramp at the rate the certificate leaves: the intent's own rate
  ‖dû_int/dt‖ ≤ ‖GÂ‖ x̂max + ‖GB̂‖ ûmax + ‖u1‖ in its mode û_int = G x̂ + u0 + u1 s, so a ramp of
  ‖ḋ‖ ≤ rate_bound − that keeps ‖dû/dt‖ within the rate bound of Thm 4.2 (i) (a ramp uses the r̄
  budget, which ω already assumes is spent, so it does not raise ω).

With margin `measured`, a measured V_g(t_k) that is below ω(t_k) restarts ω from it
(`JumpMonitor.observe`): the same bound, tighter; the interface's monitor observes the same samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .controllers import Mode
from .errors import InputError
from .jumps import JumpMonitor
from .systems import Problem

POLICIES = ("off", "clip", "spread")
MARGINS = ("apriori", "measured")
SAFETY = 1e-9         # × ε: an applied jump stays this far inside the allowance, far above the rounding of δ
                      # that a reader recomputes from û(τ⁺) − û(τ⁻) (~1e-16 ‖û‖ r̄3)


@dataclass(frozen=True)
class GovernorOptions:
    policy: str = "spread"
    margin: str = "apriori"

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise InputError(f"governor.policy: expected one of {POLICIES}, got {self.policy!r}")
        if self.margin not in MARGINS:
            raise InputError(f"governor.margin: expected one of {MARGINS}, got {self.margin!r}")

    @property
    def active(self) -> bool:
        return self.policy != "off"


@dataclass(frozen=True)
class Limit:
    """A jump of the controller the governor limited: sizes are ‖M^{1/2} S δ‖."""

    t: float
    wanted: float        # the jump the controller asked for (with what was still withheld)
    applied: float       # the admissible part applied at t
    allowance: float     # ε − ω(t⁻)
    withheld: float      # ‖d‖ after it

    def describe(self, policy: str) -> str:
        share = 100.0 * self.applied / self.wanted if self.wanted > 0 else 100.0
        then = "released as the margin allows" if policy == "spread" else "withheld until the next jump"
        return (f"jump of û at τ = {self.t:.9g} limited by the governor ({policy}): applied {share:.3g} % "
                f"(‖M^½Sδ‖ {self.applied:.6g} of {self.wanted:.6g}, allowance {self.allowance:.6g}); "
                f"‖d‖ = {self.withheld:.6g} {then}")


def intent_rate_bound(problem: Problem, mode: Mode) -> float:
    """sup of ‖dû_int/dt‖ = ‖G(Â x̂ + B̂ û) + u1‖ over the abstract domain (inf if a needed bound is missing)."""
    a = problem.abstract
    terms = ((float(np.linalg.norm(mode.G @ a.A, 2)), problem.xhat_max),
             (float(np.linalg.norm(mode.G @ a.B, 2)), problem.uhat_max))
    out = float(np.linalg.norm(mode.u1))
    for gain, bound in terms:
        if gain > 0:
            out += np.inf if bound is None else gain * bound
    return out


class Governor:
    """State of the governor: the withheld part d(t) = d_ref − ḋ (t − t_ref) and the jump monitor."""

    def __init__(self, problem: Problem, cert: Certificate, rbar_max: float, step: float,
                 options: GovernorOptions, t0: float, v0: float) -> None:
        self.problem, self.cert, self.options, self.step = problem, cert, options, float(step)
        self.eps = problem.epsilon
        r = (cf.rbar1(problem, cert), cf.rbar2(problem, cert), cf.rbar3(cert))
        self.rate_bound = cf.rate_bound(*r, rbar_max, problem.xhat_max, problem.uhat_max)
        self.monitor = JumpMonitor(cert, problem.epsilon, rbar_max, t0, v0)
        mr = problem.abstract.m
        self.d_ref, self.t_ref, self.ddot = np.zeros(mr), float(t0), np.zeros(mr)
        self.limits: list[Limit] = []
        self.released = 0            # release jumps made (spread)

    @property
    def spreading(self) -> bool:
        return self.options.policy == "spread"

    def withheld(self, t: float) -> np.ndarray:
        """d(t) = û_int(t) − û(t)."""
        return self.d_ref - self.ddot * (t - self.t_ref)

    def observe(self, t: float, v: float) -> None:
        """A measured V_g(t) (margin `measured`); ignored with margin `apriori`."""
        if self.options.margin == "measured":
            self.monitor.observe(t, v)

    def _admit(self, t: float, wanted: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(the applied part of `wanted`, its wanted size, the allowance), and the monitor records the jump."""
        size = cf.jump_size(self.cert, wanted)
        allowance = self.eps - self.monitor.omega(t)
        room = allowance - SAFETY * self.eps
        scale = 1.0 if size <= room else max(room, 0.0) / size
        applied = wanted * scale
        if np.any(applied):
            self.monitor.check(t, applied)
        return applied, size, allowance

    def jump(self, t: float, wanted: np.ndarray) -> np.ndarray:
        """The controller's jump at t: the applied δ (the rest is withheld; the ramp stops until t_{k+1})."""
        applied, size, allowance = self._admit(t, wanted)
        self.d_ref, self.t_ref, self.ddot = wanted - applied, float(t), np.zeros_like(wanted)
        if np.any(self.d_ref):
            self.limits.append(Limit(float(t), size, cf.jump_size(self.cert, applied), allowance,
                                     float(np.linalg.norm(self.d_ref))))
        return applied

    def release(self, t: float, mode: Mode) -> np.ndarray:
        """Spread, at a planner step t with the intent's `mode`: the admissible jump of the withheld rest,
        then the ramp for [t, t + h]. Returns the jump applied at t (zero if none)."""
        d = self.withheld(t)
        if not self.spreading or not np.any(d):
            return np.zeros_like(d)
        applied, _, _ = self._admit(t, d)
        if np.any(applied):
            self.released += 1
        d = d - applied
        norm = float(np.linalg.norm(d))
        room = (self.rate_bound - intent_rate_bound(self.problem, mode)) * (1 - SAFETY)
        rate = min(max(room, 0.0), norm / self.step) if norm > 0 else 0.0
        self.d_ref, self.t_ref, self.ddot = d, float(t), (d * (rate / norm) if rate > 0 else np.zeros_like(d))
        return applied

    def intent_mode(self, applied: Mode, t: float) -> Mode:
        """û_int = û + d on the segment starting at t."""
        return Mode(applied.G, applied.u0 + self.withheld(t), applied.u1 - self.ddot)

    def applied_mode(self, intent: Mode, t: float) -> Mode:
        """û = û_int − d on the segment starting at t."""
        return Mode(intent.G, intent.u0 - self.withheld(t), intent.u1 + self.ddot)

    def summary(self, t: float) -> dict[str, object]:
        """Counts for reports, with ‖d‖ still withheld at t."""
        return {"governor": self.options.policy, "governor_margin": self.options.margin,
                "jumps_limited": len(self.limits), "releases": self.released,
                "withheld_at_end": float(np.linalg.norm(self.withheld(t)))}
