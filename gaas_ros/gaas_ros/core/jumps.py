"""Checks of jumps of û against Cor. 4.3, with ω propagated from the last jump.

Read literally, Cor. 4.3 computes ω(τ) from t0 and V_g(t0) for every jump. Its proof bounds
V_g(τ⁻) by ω(τ), which ignores earlier jumps, so a burst of jumps that each pass can still break
ε (docs/several_jumps.md has the counterexample). The sound a-priori bound restarts the comparison
lemma at each jump τ_j from V̄(τ_j⁺) = ω(τ_j⁻) + ‖M^{1/2} S δ_j‖. (The governor's margin `measured` adds
a bound from measurements on top of this one, core/governor.py; it never lowers ω.)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import certificate as cf
from .certificate import Certificate


@dataclass(frozen=True)
class JumpCheck:
    t: float
    delta: list[float]
    size: float               # ‖M^{1/2} S δ‖
    omega_literal: float      # ω(τ) from t0, V_g(t0): the Corollary read literally
    omega: float              # ω(τ⁻) propagated from the last jump
    allowance: float          # ε − ω(τ⁻): the largest size the a-priori check admits
    apriori_ok: bool          # size ≤ ε − ω(τ⁻)          (sound, used in verdicts)
    literal_ok: bool          # size ≤ ε − ω_literal(τ)    (shown only to expose the difference)
    v_minus: float | None     # measured V_g(τ⁻)
    v_plus: float | None      # measured V_g(τ⁺)
    measured_ok: bool | None  # V_g(τ⁻) + size ≤ ε

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


class JumpMonitor:
    """Stateful a-priori and measured checks of every jump, in time order."""

    def __init__(self, cert: Certificate, epsilon: float, rbar_max: float, t0: float, v0: float) -> None:
        self.cert, self.eps, self.rmax = cert, float(epsilon), float(rbar_max)
        self.t0, self.v0 = float(t0), float(v0)
        self.t_ref, self.v_ref = self.t0, self.v0
        self.checks: list[JumpCheck] = []

    def omega(self, t: float) -> float:
        """The propagated a-priori bound on V_g(t⁻)."""
        return cf.decay_bound(t, self.t_ref, self.v_ref, self.cert.a1, self.rmax)

    def check(self, t: float, delta: np.ndarray, v_minus: float | None = None,
              v_plus: float | None = None) -> JumpCheck:
        size = cf.jump_size(self.cert, np.asarray(delta, dtype=float))
        omega = self.omega(t)
        literal = cf.decay_bound(t, self.t0, self.v0, self.cert.a1, self.rmax)
        measured = None if v_minus is None else bool(v_minus + size <= self.eps)
        result = JumpCheck(float(t), [float(d) for d in np.ravel(delta)], size, literal, omega, self.eps - omega,
                           cf.jump_allowed(size, omega, self.eps), cf.jump_allowed(size, literal, self.eps),
                           v_minus, v_plus, measured)
        self.t_ref, self.v_ref = float(t), omega + size     # V̄(τ⁺) = ω(τ⁻) + ‖M^{1/2} S δ‖
        self.checks.append(result)
        return result
