"""The relation a run keeps: the problem, its certificate and the drift budget r̄max, with the figures derived
from them (r̄1, r̄2, r̄3, the signals' budget, the drift level, the rate bound) computed once.

The formulas, with their citations, are in core/certificate.py; this is where a run takes them from.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from . import certificate as cf
from .certificate import Certificate
from .systems import Problem

if TYPE_CHECKING:
    from .synthesis import SynthesisResult


@dataclass(frozen=True, eq=False)
class Relation:
    """(problem, certificate, r̄max): what the monitor, the governor and the sampled-data check are judged on."""

    problem: Problem
    cert: Certificate
    rbar_max: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "rbar_max", float(self.rbar_max))

    @cached_property
    def rbars(self) -> tuple[float, float, float]:
        """(r̄1, r̄2, r̄3) at the certificate's Q, R, S (eqs. linear bounded var1–3)."""
        return cf.rbar1(self.problem, self.cert), cf.rbar2(self.problem, self.cert), cf.rbar3(self.cert)

    @property
    def rbar1(self) -> float:
        return self.rbars[0]

    @property
    def rbar2(self) -> float:
        return self.rbars[1]

    @property
    def rbar3(self) -> float:
        return self.rbars[2]

    @cached_property
    def budget(self) -> float:
        """r̄max − r̄_w w̄: what a declared disturbance leaves of r̄max for r̄(x̂, û, dû/dt) (docs/robustness.md,
        (R3)); r̄max without one."""
        return self.rbar_max - cf.disturbance_drift(self.problem, self.cert)

    @cached_property
    def drift_level(self) -> float:
        """2 r̄max / a1, the level V_g decays to (Thm 4.2 (i)); ω and the jump room keep r̄max."""
        return cf.drift_level(self.rbar_max, self.cert.a1)

    @cached_property
    def rate_bound(self) -> float:
        """The largest ‖dû/dt‖ the abstract signals may keep to under the budget (Thm 4.2 (i), (R3))."""
        return cf.rate_bound(*self.rbars, self.budget, self.problem.xhat_max, self.problem.uhat_max)

    def tolerated_disturbance(self, rate: float) -> float:
        """The largest w̄ this certificate tolerates at (just above, by 1e-9: its verified rate bound stays ≥
        `rate` after rounding) the rate, E the declared one or I (max_disturbance; docs/robustness.md (R4))."""
        p = self.problem
        rw = cf.rbar_w(p.with_disturbance_bound(0.0), self.cert)
        return cf.largest_disturbance(*self.rbars, rw, self.rbar_max, rate * (1 + 1e-9), p.xhat_max, p.uhat_max)

    def rbar(self, xhat_norm, uhat_norm, rate_norm):
        """r̄(x̂, û, dû/dt) = r̄1‖x̂‖ + r̄2‖û‖ + r̄3‖dû/dt‖ (Thm 4.2 (i)); norms may be arrays of one shape."""
        return cf.rbar(*self.rbars, xhat_norm, uhat_norm, rate_norm)


class WithRelation:
    """The problem, certificate and r̄max of a value that holds a `relation`, by name."""

    relation: Relation

    @property
    def problem(self) -> Problem:
        return self.relation.problem

    @property
    def cert(self) -> Certificate:
        return self.relation.cert

    @property
    def rbar_max(self) -> float:
        return self.relation.rbar_max


@dataclass(frozen=True, eq=False)
class Resolved(WithRelation):
    """A scenario resolved (Scenario.resolve): its relation, and the synthesis result if it was synthesized
    (its problem then carries the certified ε, and with max_disturbance w̄)."""

    relation: Relation
    synthesis: SynthesisResult | None = None
