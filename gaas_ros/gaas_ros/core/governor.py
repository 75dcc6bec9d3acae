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
  budget, which ω already assumes is spent, so it does not raise ω). Under a declared disturbance
  ‖w‖ ≤ w̄ the rate bound is that of r̄max − r̄_w w̄ (docs/robustness.md (R3)); ω keeps r̄max.

With margin `measured` the room is also bounded by what the measured V_g(t_k) leaves: the allowance
is ε minus the LARGER of the a-priori ω(τ⁻) and the bound propagated from the last measurement through
the held loop (sampled.StepBounds: within the step G V + c + J Σσ ≤ ε, and the next step's start
ρ V + c + J Σσ (+ σ at a step) within (ε − c)/G). So a jump is never released that the measurement cannot
afford, between samples too; a step at which even no jumps keep that bound within ε is refused up front.

Jump fraction f (docs/sampled_data.md §1): jumps are admitted with ‖M^{1/2}Sδ‖ ≤ f (ε − ω_f(τ⁻)), ω_f
propagated with S/f (the propagated Corollary with S/f). f = 1 is Cor. 4.3 for the continuous
interface; the nodes hold u over each step, and the sampled-data certificate (core/sampled.py)
keeps V_g ≤ ε between samples too for f up to the largest it certifies at h. `auto` (default) takes
that f at the planner's step, or f = 1 with a note when h certifies none (or with margin `measured`,
which the sampled certificate does not cover). `jump_fraction` decides f for the whole run: the
interface's monitor judges every jump at the same f (core/jumps.py), so it never fails a governed jump.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from . import certificate as cf, jumps
from .controllers import Mode
from .errors import InputError
from .jumps import JumpMonitor
from .relation import Relation
from .sampled import StepBounds, sampled_certificate, step_bounds
from .steps import StepGrid
from .systems import Problem

POLICIES = ("off", "clip", "spread")
MARGINS = ("apriori", "measured")
SAFETY = 1e-9         # × ε: an applied jump stays this far inside the allowance, far above the rounding of δ
                      # that a reader recomputes from û(τ⁺) − û(τ⁻) (~1e-16 ‖û‖ r̄3)


@dataclass(frozen=True)
class GovernorOptions:
    policy: str = "spread"
    margin: str = "apriori"
    jump_fraction: float | str = "auto"     # f in [0, 1], or "auto" (the sampled certificate's at the step)

    def __post_init__(self) -> None:
        if self.policy not in POLICIES:
            raise InputError(f"governor.policy: expected one of {POLICIES}, got {self.policy!r}")
        if self.margin not in MARGINS:
            raise InputError(f"governor.margin: expected one of {MARGINS}, got {self.margin!r}")
        f = self.jump_fraction
        if f != "auto":
            checked_fraction(f, "governor.jump_fraction")
        if self.margin == "measured" and f not in ("auto", 1, 1.0):
            raise InputError(f"governor.jump_fraction: {f} < 1 needs margin 'apriori' (the sampled-data "
                             "certificate does not cover ω restarted from measurements)")

    @property
    def active(self) -> bool:
        return self.policy != "off"

    @property
    def measures(self) -> bool:
        """Active with margin `measured`: the planner, the interface and the simulator observe V_g(t_k)."""
        return self.active and self.margin == "measured"

    def check_mode(self, mode: str, margin_name: str = "governor.margin") -> None:
        """Margin `measured` needs V_g measured at the steps at which û is applied: offline `sampled`, live
        `lockstep`. In `continuous` there are no steps; in `realtime` u follows û a sample late, so jumps that
        the measurement admits can break ε there (docs/governor.md). An InputError names the mode and the
        margin as `margin_name` (the scenario key, or the parameter or flag that set it)."""
        if self.measures and mode not in ("sampled", "lockstep"):
            need = "mode 'lockstep'" if mode == "realtime" else "simulation.mode 'sampled'"
            raise InputError(f"{margin_name}: 'measured' needs {need} (V_g measured at the planner's steps, û "
                             f"applied at its stamp), not {mode!r}; use margin 'apriori'")

    def overridden(self, policy: str | None, margin: str | None, fraction: str | None,
                   names: Mapping[str, str]) -> "GovernorOptions":
        """These options with the non-empty overrides of a command line or node parameters. An error in an
        override names it as `names` gives it (policy, margin, jump_fraction → e.g. '--governor-margin')."""
        given = {k: v for k, v in (("policy", policy), ("margin", margin), ("jump_fraction", fraction)) if v}
        f = self.jump_fraction if not fraction else fraction_from_text(fraction, names["jump_fraction"])
        try:
            return GovernorOptions(policy or self.policy, margin or self.margin, f)
        except InputError as exc:
            key, _, rest = str(exc).partition(": ")
            field = key.removeprefix("governor.")
            if not given:
                raise
            if field in given:
                raise InputError(f"{names[field]}: {rest}") from None
            raise InputError(f"{exc} (with {', '.join(f'{names[k]} {v}' for k, v in given.items())})") from None

    def fraction_to_certify(self) -> float:
        """The smallest jump fraction a run at some step can take (jump_fraction): 0 with `auto` (the run then
        takes whatever is certified), the number given, 1 with the measured margin of an active governor. The
        step h* for it is the largest step at which the run's own fraction is certified."""
        if self.measures:
            return 1.0
        return 0.0 if self.jump_fraction == "auto" else float(self.jump_fraction)


@dataclass(frozen=True)
class Limit:
    """Something the governor held back: a jump (sizes ‖M^{1/2} S δ‖) or a ramp (rates ‖dû/dt‖)."""

    t: float
    wanted: float        # the jump (with what was still withheld) or the rate the controller asked for
    applied: float       # the admissible part applied from t
    allowance: float     # jump: f (ε − ω_f(t⁻)); rate: the rate bound
    withheld: float      # ‖d‖ at t
    kind: str = "jump"   # "jump" | "rate"

    def describe(self, policy: str) -> str:
        then = "released as the margin allows" if policy == "spread" else "withheld until the next jump"
        if self.kind == "rate":
            return (f"rate of û from t = {self.t:.9g} limited by the governor ({policy}): ‖dû/dt‖ {self.applied:.6g} "
                    f"of {self.wanted:.6g} (rate bound {self.allowance:.6g}); the excess is withheld, {then}")
        share = 100.0 * self.applied / self.wanted if self.wanted > 0 else 100.0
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


def checked_fraction(f: object, where: str) -> float:
    """A jump fraction f in [0, 1] (not a bool, not nan), or an InputError naming `where` ('auto' allowed there)."""
    return jumps.checked_fraction(f, where, auto=True)


def fraction_from_text(text: str, where: str) -> float | str:
    """A jump fraction from a command line or a node parameter: `auto` or a number."""
    if text == "auto":
        return text
    try:
        return checked_fraction(float(text), where)
    except ValueError:
        raise InputError(f"{where}: expected 'auto' or a number in [0, 1], got {text!r}") from None


def jump_fraction(relation: Relation, step: float, options: GovernorOptions, v0: float) -> tuple[float, str]:
    """(f, how it was chosen): THE jump fraction of a run whose input is held over steps h (the one place that
    decides it). The governor admits jumps at f, the interface node (lockstep and realtime) and `gaas simulate
    --mode sampled` judge every jump at f (core/monitor.py), and `gaas launch` and `gaas verify` run the
    sampled-data check at h for f. The option's number; with the measured margin of an active governor 1; for
    `auto`, with the governor on or off, the largest f the sampled-data certificate admits at h (capped at 1),
    or 1 (the Corollary, with a note) when h admits none. (`gaas simulate --mode continuous` applies u = u_g at
    every instant: its monitor keeps f = 1, its governor this f, docs/monitor.md.)"""
    f = options.jump_fraction
    if f != "auto":
        return float(f), "given"
    if options.measures:
        return 1.0, "the Corollary's: the measured margin is outside the sampled-data certificate"
    best = sampled_certificate(relation, step, v0).jump_fraction_certified
    if not best >= 0:
        return 1.0, (f"the Corollary's: the sampled-data certificate admits no jumps at h = {step:g} s "
                     "(`gaas max-step`)")
    return min(float(best), 1.0), f"the largest the sampled-data certificate admits at h = {step:g} s"


def governable_step(relation: Relation, step: float) -> StepBounds:
    """The held-loop bounds the measured margin needs at step h, or an InputError when even no jumps keep
    them within ε there (refused up front: the measured margin could not be governed soundly)."""
    held = step_bounds(relation, step)
    why = held.governable(relation.problem.epsilon)
    if why is not None:
        raise InputError(f"governor.margin: 'measured' cannot be governed soundly at the step h = {step:g} s: "
                         f"{why}; use margin 'apriori' with the sampled-data jump fraction, or a smaller step")
    return held


class Governor:
    """State of the governor: the withheld part d(t) = d_ref − ḋ (t − t_ref) and the jump monitor."""

    def __init__(self, relation: Relation, step: float, options: GovernorOptions, t0: float, v0: float) -> None:
        problem, cert = relation.problem, relation.cert
        self.problem, self.cert, self.options, self.step = problem, cert, options, float(step)
        self.eps = problem.epsilon
        # the abstract signals' share of r̄max: r̄max − r̄_w w̄ under a declared disturbance (docs/robustness.md (R3));
        # ω, and with it the jump room, keeps r̄max
        self.rate_bound = relation.rate_bound
        self.fraction, self.note = jump_fraction(relation, step, options, v0)
        # ω_f: the interface's rule
        self.monitor = JumpMonitor(cert, problem.epsilon, relation.rbar_max, t0, v0, self.fraction)
        self.t0 = float(t0)
        self.grid = StepGrid(self.t0, self.step)                        # the planner's steps t0 + i h
        self.held = None
        if options.measures:
            self.held = governable_step(relation, self.step)
        self.measured: tuple[float, float] = (float(t0), float(v0))    # the last (t_k, V_g(t_k⁺)) measured
        self.since: list[tuple[float, float]] = []                      # (τ, ‖M^{1/2}Sδ‖) applied after it
        mr = problem.abstract.m
        self.d_ref, self.t_ref, self.ddot = np.zeros(mr), float(t0), np.zeros(mr)
        self.empty_at: float | None = None      # the step at which the current ramp empties d
        self.holding_rate = False               # the intent's mode ramps faster than the bound: excess held
        self.limits: list[Limit] = []
        self.released = 0            # release jumps made (spread)

    @property
    def spreading(self) -> bool:
        return self.options.policy == "spread"

    def withheld(self, t: float) -> np.ndarray:
        """d(t) = û_int(t) − û(t)."""
        return self.d_ref - self.ddot * (t - self.t_ref)

    def observe(self, t: float, v: float) -> None:
        """A measured V_g(t_k⁺) (after the jumps at t_k; margin `measured`); ignored with margin `apriori`."""
        if self.held is not None and t >= self.measured[0]:
            self.measured = (float(t), float(v))
            self.since = [(tau, s) for tau, s in self.since if tau > t]

    def measured_allowance(self, t: float) -> float:
        """The largest ‖M^{1/2}Sδ‖ of a jump at t that the bound propagated from the last measurement affords
        (inf with margin `apriori`). Steps are t0 + i h; a jump exactly at a step starts that step."""
        if self.held is None:
            return np.inf
        hb, eps = self.held, self.eps
        t_m, V = self.measured
        on = lambda s: abs(s - round(s)) < 1e-9  # noqa: E731
        pos = (t - self.t0) / self.step
        i = int(round((t_m - self.t0) / self.step))
        at_step = on(pos)
        last = int(round(pos)) - 1 if at_step else int(np.floor(pos))     # the step whose interval holds t
        grid = self.grid.time_of
        if at_step and last < i:                                  # at the measured step itself, after it
            return (eps - hb.c) / hb.G - V - sum(s for tau, s in self.since if tau <= t)
        while i < last:                                           # whole steps since the measurement
            inside = sum(s for tau, s in self.since if grid(i) < tau and not on((tau - self.t0) / self.step)
                         and tau < grid(i + 1))
            at_end = sum(s for tau, s in self.since if on((tau - self.t0) / self.step)
                         and int(round((tau - self.t0) / self.step)) == i + 1)
            V = hb.rho * V + hb.c + hb.J * inside + at_end
            i += 1
        inside = sum(s for tau, s in self.since if grid(i) < tau < t and not on((tau - self.t0) / self.step))
        if at_step:
            already = sum(s for tau, s in self.since if tau == t)
            return (eps - hb.c) / hb.G - (hb.rho * V + hb.c + hb.J * inside) - already
        return min(eps - hb.c - hb.G * V, (eps - hb.c) / hb.G - hb.rho * V - hb.c) / hb.J - inside

    def _admit(self, t: float, wanted: np.ndarray) -> tuple[np.ndarray, float, float]:
        """(the applied part of `wanted`, its wanted size, the allowance f (ε − ω_f)); the monitor records it."""
        size = cf.jump_size(self.cert, wanted)
        # ε − max(ω_f(τ⁻), the bound propagated from the measurement): the smaller allowance
        allowance = min(self.fraction * (self.eps - self.monitor.omega(t)), self.measured_allowance(t))
        margin = self.fraction * SAFETY * self.eps
        room = allowance - margin
        scale = 1.0 if size <= room else (room / size if room > margin else 0.0)   # no jumps of rounding size
        applied = wanted * scale
        if np.any(applied):
            self.monitor.check(t, applied)
            if self.held is not None:
                self.since.append((float(t), cf.jump_size(self.cert, applied)))
        return applied, size, allowance

    def jump(self, t: float, wanted: np.ndarray, intent: Mode) -> np.ndarray:
        """The controller's jump at t into the mode `intent`: the applied δ (the rest is withheld)."""
        applied, size, allowance = self._admit(t, wanted)
        self.d_ref, self.t_ref = wanted - applied, float(t)          # (retune sets the ramp)
        if np.any(self.d_ref):
            self.limits.append(Limit(float(t), size, cf.jump_size(self.cert, applied), allowance,
                                     float(np.linalg.norm(self.d_ref))))
        self.retune(t, intent)
        return applied

    def release(self, t: float, intent: Mode) -> np.ndarray:
        """Spread, at a planner step t: the admissible jump of the withheld rest, then the ramp for [t, t + h].
        Returns the jump applied at t (zero if none)."""
        d = self.withheld(t)
        if self.empty_at is not None and t >= self.empty_at - 1e-9 * self.step:
            d = np.zeros_like(d)                 # the ramp was to empty d by now: drop its rounding residue
        applied = np.zeros_like(d)
        if self.spreading and np.any(d):
            applied, _, _ = self._admit(t, d)
            if np.any(applied):
                self.released += 1
        self.d_ref, self.t_ref = d - applied, float(t)
        self.retune(t, intent, at_step=True)
        return applied

    def retune(self, t: float, intent: Mode, at_step: bool = False) -> None:
        """The ramp of d from t on, in the intent's mode `intent` (at every switch and step, so that
        ‖dû/dt‖ ≤ rate bound holds in each mode it covers, Thm 4.2 (i)).

        A time-only mode (G = 0) whose rate ‖u1‖ exceeds the bound has the excess held back into d
        (reported like a limited jump). Otherwise spread ramps d out at the room the intent leaves,
        rate bound − sup ‖dû_int/dt‖, at most ‖d‖/h (d reaches 0 no earlier than the next step)."""
        d = self.withheld(t)
        self.d_ref, self.t_ref, self.ddot, self.empty_at = d, float(t), np.zeros_like(d), None
        cap = self.rate_bound * (1 - SAFETY)
        speed = float(np.linalg.norm(intent.u1))
        if not np.any(intent.G) and speed > cap:
            self.ddot = -intent.u1 * (1 - cap / speed)            # d grows by the excess: ‖dû/dt‖ = cap
            if not self.holding_rate:
                self.limits.append(Limit(float(t), speed, cap, self.rate_bound, float(np.linalg.norm(d)), "rate"))
            self.holding_rate = True
            return
        self.holding_rate = False
        norm = float(np.linalg.norm(d))
        if not self.spreading or norm == 0:
            return
        room = cap - intent_rate_bound(self.problem, intent)
        rate = min(max(room, 0.0), norm / self.step)
        if rate > 0:
            self.ddot = d * (rate / norm)
            if at_step and rate == norm / self.step:
                self.empty_at = t + self.step

    def intent_mode(self, applied: Mode, t: float) -> Mode:
        """û_int = û + d on the segment starting at t."""
        return Mode(applied.G, applied.u0 + self.withheld(t), applied.u1 - self.ddot)

    def applied_mode(self, intent: Mode, t: float) -> Mode:
        """û = û_int − d on the segment starting at t."""
        return Mode(intent.G, intent.u0 - self.withheld(t), intent.u1 + self.ddot)

    def summary(self, t: float) -> dict[str, object]:
        """Counts for reports, with ‖d‖ still withheld at t."""
        return {"governor": self.options.policy, "governor_margin": self.options.margin,
                "jump_fraction": self.fraction, "jump_fraction_note": self.note,
                "jumps_limited": sum(lim.kind == "jump" for lim in self.limits),
                "rates_limited": sum(lim.kind == "rate" for lim in self.limits), "releases": self.released,
                "withheld_at_end": float(np.linalg.norm(self.withheld(t)))}
