"""Checks of jumps of û against Cor. 4.3, with ω propagated from the last jump, at a jump fraction f.

Read literally, Cor. 4.3 computes ω(τ) from t0 and V_g(t0) for every jump. Its proof bounds
V_g(τ⁻) by ω(τ), which ignores earlier jumps, so a burst of jumps that each pass can still break
ε (docs/several_jumps.md has the counterexample). The sound a-priori bound restarts the comparison
lemma at each jump τ_j from V̄(τ_j⁺) = ω(τ_j⁻) + ‖M^{1/2} S δ_j‖. (The governor's margin `measured` adds
a bound from measurements on top of this one, core/governor.py; it never lowers ω.)

Jump fraction f (docs/sampled_data.md §1): under a zero-order hold at step h the loop keeps V_g ≤ ε only
for jumps that use at most the fraction f of the allowance that h was certified for. A jump passes iff
‖M^{1/2}Sδ‖ ≤ f (ε − ω_f(τ⁻)) with ω_f ≤ ε, where ω_f is the propagated ω in which each jump raises the
bound by ‖M^{1/2}Sδ‖ / f (the propagated check on S/f, the sampled certificate's class (S11)). f = 1 is the
continuous Corollary and the chain above; the governor admits its jumps by the same rule (core/governor.py).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import certificate as cf
from .certificate import Certificate
from .errors import InputError

CONTINUOUS = 1.0      # the jump fraction of the continuous Corollary (u = u_g applied at every instant)


@dataclass(frozen=True)
class JumpCheck:
    t: float
    delta: list[float]
    size: float               # ‖M^{1/2} S δ‖
    omega_literal: float      # ω(τ) from t0, V_g(t0): the Corollary read literally
    omega: float              # ω_f(τ⁻) propagated from the last jump (each jump adds size / f)
    allowance: float          # f (ε − ω_f(τ⁻)): the largest size the a-priori check admits
    apriori_ok: bool          # size ≤ f (ε − ω_f(τ⁻))           (sound, used in verdicts)
    literal_ok: bool          # size ≤ f (ε − ω_literal(τ))       (shown only to expose the difference)
    v_minus: float | None     # measured V_g(τ⁻)
    v_plus: float | None      # measured V_g(τ⁺)
    measured_ok: bool | None  # V_g(τ⁻) + size ≤ ε
    fraction: float = CONTINUOUS   # f: the share of the Corollary's allowance ε − ω_f(τ⁻) a jump may use

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def checked_fraction(f: object, where: str = "jump fraction", auto: bool = False) -> float:
    """A jump fraction f in [0, 1] as a float (not a bool, not nan), or an InputError naming `where` (and saying
    that 'auto' is allowed there too, when it is)."""
    if isinstance(f, bool) or not isinstance(f, (int, float, np.floating)) or not 0 <= f <= 1:
        allowed_text = "'auto' or a number" if auto else "a number"
        raise InputError(f"{where}: expected {allowed_text} in [0, 1], got {f!r}")
    return float(f)


class JumpMonitor:
    """Stateful a-priori and measured checks of every jump, in time order, at jump fraction `fraction`."""

    def __init__(self, cert: Certificate, epsilon: float, rbar_max: float, t0: float, v0: float,
                 fraction: float = CONTINUOUS) -> None:
        self.cert, self.eps, self.rmax = cert, float(epsilon), float(rbar_max)
        self.fraction = checked_fraction(fraction)
        self.t0, self.v0 = float(t0), float(v0)
        self.t_ref, self.v_ref = self.t0, self.v0
        self.checks: list[JumpCheck] = []

    def omega(self, t: float) -> float:
        """The propagated a-priori bound ω_f(t⁻) (for f = 1 the bound on V_g(t⁻) of the continuous loop)."""
        return cf.decay_bound(t, self.t_ref, self.v_ref, self.cert.a1, self.rmax)

    def raised(self, size: float) -> float:
        """How much a jump of this size raises ω_f: size / f (f = 0 admits only size 0; a larger one adds its size)."""
        return size / self.fraction if self.fraction > 0 else size

    def check(self, t: float, delta: np.ndarray, v_minus: float | None = None,
              v_plus: float | None = None) -> JumpCheck:
        f = self.fraction
        size = cf.jump_size(self.cert, np.asarray(delta, dtype=float))
        omega = self.omega(t)
        literal = cf.decay_bound(t, self.t0, self.v0, self.cert.a1, self.rmax)
        measured = None if v_minus is None else bool(v_minus + size <= self.eps)
        result = JumpCheck(float(t), [float(d) for d in np.ravel(delta)], size, literal, omega,
                           f * (self.eps - omega), cf.jump_allowed(size, omega, self.eps, f),
                           cf.jump_allowed(size, literal, self.eps, f), v_minus, v_plus, measured, f)
        self.t_ref, self.v_ref = float(t), omega + self.raised(size)   # V̄(τ⁺) = ω(τ⁻) + ‖M^{1/2} S δ‖ / f
        self.checks.append(result)
        return result
