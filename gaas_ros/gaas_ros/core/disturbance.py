"""The declared mismatch w of x' = A x + B u + E w: the signals that drive runs with it, and the residual
test of the assumption ‖w‖ ≤ w̄ (docs/robustness.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError
from .fields import KeyMap, choice, integer, numbers, positive
from . import certificate as cf
from .sampled import flow, gain_integral, log_norm
from .steps import StepGrid
from .systems import Disturbance, Problem, as_vector, zoh

SIGNALS = ("constant", "sinusoid", "random", "worst_case")
GRID = 64                 # subintervals of a step for the upper integral of β(h) (docs/robustness.md, (R5))
MISMATCH_RTOL = 1e-9      # relative: a residual beyond its bound (1 + 1e-9) proves ‖w‖ > w̄ (rounding of r_k)


@dataclass(frozen=True)
class Signal:
    """w(t) for a run: `constant` (value), `sinusoid` (amplitude·sin 2πft), `random` (piecewise constant on
    [kT, (k+1)T), uniform in the ball ‖w‖ ≤ w̄, from `seed`), `worst_case` (w̄ EᵀMe/‖EᵀMe‖, the w that
    maximises dV_g/dt). `scale` multiplies every kind, so a run can be pushed past w̄ on purpose."""

    kind: str
    value: np.ndarray | None = None
    amplitude: np.ndarray | None = None
    frequency: float = 0.0
    seed: int = 0
    period: float = 0.0
    scale: float = 1.0

    @property
    def state_dependent(self) -> bool:
        return self.kind == "worst_case"

    def at(self, t: float, dist: Disturbance, M: np.ndarray | None = None, e: np.ndarray | None = None
           ) -> np.ndarray:
        """w(t); worst_case needs M and the tracking error e = x − P x̂ − S û (w = 0 where EᵀMe = 0)."""
        n_w = dist.n_w
        if self.kind == "constant":
            w = self.value
        elif self.kind == "sinusoid":
            w = self.amplitude * np.sin(2 * np.pi * self.frequency * t)
        elif self.kind == "random":
            k = int(np.floor(t / self.period + 1e-12))
            rng = np.random.default_rng([self.seed, max(k, 0)])
            d = rng.normal(size=n_w)
            w = d / np.linalg.norm(d) * dist.bound * rng.uniform() ** (1.0 / n_w)
        else:
            if M is None or e is None:
                raise ValueError("worst_case: w depends on the state (M and e are needed)")
            g = dist.E.T @ (M @ e)
            norm = float(np.linalg.norm(g))
            w = g / norm * dist.bound if norm > 0 else np.zeros(n_w)
        return self.scale * np.asarray(w, dtype=float)

    def breaks(self, t0: float, t1: float) -> list[float]:
        """The times in (t0, t1) where a piecewise-constant signal changes (random: multiples of T)."""
        if self.kind != "random":
            return []
        k0, k1 = int(np.floor(t0 / self.period)) + 1, int(np.ceil(t1 / self.period))
        return [k * self.period for k in range(k0, k1) if t0 < k * self.period < t1]


def parse_signal(v: Any, path: str, n_w: int) -> Signal:
    """`disturbance.signal`: one of SIGNALS with its keys (see Signal)."""
    m = KeyMap(v, path)
    kind = m.get("type", choice(SIGNALS))
    scale = m.get("scale", lambda x, k: positive(x, k), 1.0)
    vec = lambda x, k: as_vector(numbers(x, k), k, n_w)  # noqa: E731
    if kind == "constant":
        sig = Signal(kind, value=m.get("value", vec), scale=scale)
    elif kind == "sinusoid":
        sig = Signal(kind, amplitude=m.get("amplitude", vec), frequency=m.get("frequency", positive), scale=scale)
    elif kind == "random":
        sig = Signal(kind, seed=m.get("seed", integer, 0), period=m.get("period", positive), scale=scale)
    else:
        sig = Signal(kind, scale=scale)
    m.done()
    return sig


class Drive:
    """w(t) of a run and E: the signal evaluated on the state (worst_case needs e = x − P x̂ − S û). The one
    evaluation of w_k: `gaas simulate` and the plant node both take it from here."""

    def __init__(self, problem: Problem, cert: cf.Certificate, signal: Signal) -> None:
        assert problem.disturbance is not None, "simulate checks that a signal has a declared disturbance"
        self.dist, self.signal, self.cert = problem.disturbance, signal, cert
        self.E = self.dist.E
        self.held: tuple[int, np.ndarray] | None = None     # random: (k, w) of the last period [kT, (k+1)T)

    def at(self, t: float, x: np.ndarray, xhat: np.ndarray, uhat: np.ndarray) -> np.ndarray:
        s = self.signal
        if s.kind == "random":                              # drawn once per period (its generator is costly)
            k = int(np.floor(t / s.period + 1e-12))
            if self.held is None or self.held[0] != k:
                self.held = (k, s.at(t, self.dist))
            return self.held[1]
        e = x - self.cert.P @ xhat - self.cert.S @ uhat if s.state_dependent else None
        return s.at(t, self.dist, self.cert.M, e)

    def holds(self, t0: float, t1: float, step: float) -> np.ndarray:
        """The piece boundaries in (t0, t1): the signal's own breaks, or the hold grid for a signal that varies
        continuously (sinusoid, worst_case); none for a constant."""
        if self.signal.kind == "constant":
            return np.zeros(0)
        if self.signal.kind == "random":
            return np.array(self.signal.breaks(t0, t1))
        return StepGrid(0.0, step).inside(t0, t1)


def held_step(A: np.ndarray, B: np.ndarray, E: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Φ, Γ, Γ_w) of x_{k+1} = Φ x_k + Γ u_k + Γ_w w_k, u_k and w_k held over the step (the zero-order hold of
    [B E]): the plant node's step and `gaas simulate --mode sampled`'s, so that live equals offline."""
    Phi, G = zoh(A, np.hstack([B, E]), h)
    return Phi, G[:, :B.shape[1]], G[:, B.shape[1]:]


def residual_gain(M: np.ndarray, A: np.ndarray, E: np.ndarray, h: float, n_grid: int = GRID) -> float:
    """β(h) ≥ ∫_0^h ‖M^{1/2} e^{Aσ} E‖ dσ (docs/robustness.md, (R5)): the upper Riemann sum on n_grid
    subintervals with ‖M^{1/2} e^{A(σ+δ)} E‖ ≤ e^{μ_M(A) δ} ‖M^{1/2} e^{Aσ} E‖."""
    return _beta(*_factor(M), A, E, h, n_grid)


def _factor(M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, F⁻¹) with M = FᵀF, the factor every M-norm of the project is computed with (certificate.Metric)."""
    metric = cf.Metric.of(M)
    if metric is None:
        raise InputError("the residual test needs M ≻ 0 (a verified certificate)")
    return metric.factor()


def _beta(F: np.ndarray, Fi: np.ndarray, A: np.ndarray, E: np.ndarray, h: float, n_grid: int) -> float:
    Phi, _ = flow(A, np.zeros((A.shape[0], 1)), h, n_grid)
    return gain_integral(F, Phi, E, h / n_grid, log_norm(F, Fi, A))


@dataclass(frozen=True)
class ResidualTest:
    """The assumption monitor's test for one step of length h: r_k = x_{k+1} − Φ x_k − Γ u_k is what w did
    over the step, and ‖w‖ ≤ w̄ gives ‖M^{1/2} r_k‖ ≤ β(h) w̄ + ν̄ (‖M^{1/2}‖ + ‖M^{1/2} Φ‖) with ‖ν‖ ≤ ν̄ the
    measurement noise (docs/robustness.md, (R5), (R6))."""

    Phi: np.ndarray
    Gamma: np.ndarray
    Mh: np.ndarray         # F with M = FᵀF: ‖F v‖ = ‖M^{1/2} v‖
    beta: float
    noise_term: float
    bound: float           # β w̄ + noise term: the largest ‖M^{1/2} r_k‖ the assumption allows

    @staticmethod
    def build(A: np.ndarray, B: np.ndarray, M: np.ndarray, dist: Disturbance, h: float) -> ResidualTest:
        Phi, Gamma = zoh(A, B, h)
        F, Fi = _factor(M)
        beta = _beta(F, Fi, A, dist.E, h, GRID)
        noise = dist.noise * (float(np.linalg.norm(F, 2)) + float(np.linalg.norm(F @ Phi, 2)))
        return ResidualTest(Phi, Gamma, F, beta, noise, beta * dist.bound + noise)

    def residual(self, x0: np.ndarray, u: np.ndarray, x1: np.ndarray) -> float:
        """‖M^{1/2} r_k‖."""
        return float(np.linalg.norm(self.Mh @ (x1 - self.Phi @ x0 - self.Gamma @ u)))

    def rounding(self, *terms: np.ndarray) -> float:
        """What floating point alone may leave in ‖M^{1/2} r_k‖ for r_k = the difference of `terms` (x_{k+1}, Φx_k,
        Γu_k): 64 u ‖M^{1/2}‖ Σ‖term‖, u the unit roundoff (the step integrated in other pieces than Φ, Γ: a
        residual of 1e-14 at ‖x‖ = 40)."""
        size = sum(float(np.linalg.norm(v)) for v in terms)
        return 64 * float(np.finfo(float).eps) * float(np.linalg.norm(self.Mh, 2)) * size

    def mismatch(self, residual: float) -> float:
        """The smallest w̄ consistent with the residual: (‖M^{1/2} r_k‖ − noise term)⁺ / β(h)."""
        return max(residual - self.noise_term, 0.0) / self.beta if self.beta > 0 else (
            0.0 if residual <= self.noise_term else np.inf)

    def exceeded(self, residual: float, rounding: float = 0.0) -> bool:
        """True when the residual proves ‖w‖ > w̄ on this step (`rounding`: `self.rounding(x1, Φx0, Γu)`)."""
        return residual > self.bound * (1 + MISMATCH_RTOL) + rounding + 1e-15
