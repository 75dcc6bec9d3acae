"""Exact integration of the abstract closed loop x̂' = Â x̂ + B̂ û under an abstract controller.

Between events the loop is linear in ξ = (x̂, w0, w1) with û = G x̂ + w0, w0' = w1, w1' = 0, so it
is propagated with the matrix exponential. State events (switching surfaces) are located with
Brent's method to machine precision; time events (profile knots) are hit exactly. Because û
depends only on (t, x̂), the events of the whole hierarchical loop are the abstract ones.
With a governor (core/governor.py) the loop integrates the applied û = û_int − d instead of the
controller's intent û_int: d is affine in time, so every segment stays linear and exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controllers import Controller, Mode, Surface
from .errors import GaasError
from .governor import Governor
from .linalg import expm
from .roots import brentq
from .steps import StepGrid
from .systems import LTI

MAX_EVENTS = 100_000


@dataclass(frozen=True)
class Segment:
    """[t0, t1] under one mode; x̂ at t0."""

    t0: float
    t1: float
    mode: Mode
    xhat0: np.ndarray


@dataclass(frozen=True)
class Event:
    """A switch of the abstract controller at t, with û on both sides (a jump when they differ)."""

    t: float
    xhat: np.ndarray
    uhat_minus: np.ndarray
    uhat_plus: np.ndarray
    cause: str

    @property
    def delta(self) -> np.ndarray:
        """δ(τ) = û(τ⁺) − û(τ⁻) (Definition 2.2)."""
        return self.uhat_plus - self.uhat_minus

    @property
    def is_jump(self) -> bool:
        return is_jump(self.uhat_minus, self.uhat_plus)


Jump = tuple[float, np.ndarray, np.ndarray, np.ndarray]     # (τ, û(τ⁻), û(τ⁺), x̂(τ)) as abstract/jumps declares it


def step_jumps(events: list[Event]) -> list[Jump]:
    """The jumps among a step's events, as the planner declares them."""
    return [(e.t, e.uhat_minus, e.uhat_plus, e.xhat) for e in events if e.is_jump]


def is_jump(u_minus: np.ndarray, u_plus: np.ndarray) -> bool:
    """û(τ⁻) → û(τ⁺) is a discontinuity larger than the rounding of a profile's affine pieces."""
    scale = max(1.0, float(np.abs(u_minus).max(initial=0.0)), float(np.abs(u_plus).max(initial=0.0)))
    return bool(np.abs(u_plus - u_minus).max(initial=0.0) > 64 * np.finfo(float).eps * scale)


@dataclass(frozen=True)
class IntervalBound:
    """Upper bounds on sup ‖dû/dt‖, sup ‖x̂‖, sup ‖û‖ over an interval (t_{k−1}, t_k] of the abstract loop;
    inf where the planner cannot bound them. r̄ is judged on these (Thm 4.2 (i) holds for all t)."""

    rate: float
    xhat: float
    uhat: float

    @classmethod
    def at(cls, xhat: np.ndarray, uhat: np.ndarray, rate: np.ndarray) -> "IntervalBound":
        """The degenerate interval of one instant (the first sample)."""
        return cls(float(np.linalg.norm(rate)), float(np.linalg.norm(xhat)), float(np.linalg.norm(uhat)))

    def join(self, other: "IntervalBound") -> "IntervalBound":
        return IntervalBound(max(self.rate, other.rate), max(self.xhat, other.xhat), max(self.uhat, other.uhat))


SUP_GRID = 1e-3        # ‖F‖·δ on the sub-grid of the interval sups: their rigorous slack is ~(‖F‖δ)²/8 relative
SUP_POINTS = 256       # at most this many sub-intervals per segment


def _readouts(abstract: LTI, mode: Mode) -> list[np.ndarray]:
    """H with (dû/dt, x̂, û) = H ξ for ξ = (x̂, w0, w1) in one mode: dû/dt = G(Â x̂ + B̂ û) + w1, û = G x̂ + w0."""
    nr, mr = abstract.n, abstract.m
    G = mode.G
    rate = np.hstack([G @ (abstract.A + abstract.B @ G), G @ abstract.B, np.eye(mr)])
    xhat = np.hstack([np.eye(nr), np.zeros((nr, 2 * mr))])
    uhat = np.hstack([G, np.eye(mr), np.zeros((mr, mr))])
    return [rate, xhat, uhat]


@dataclass(frozen=True)
class _SupGrid:
    """What segment_sups needs of one (mode, length), computed once: W stacks the sub-grid's propagators
    e^{F s_j} (j = 0..N) and, for each readout H, H e^{F s_j}, so that W ξ0 holds every ξ(s_j) and H ξ(s_j);
    `starts` opens each of those vectors (groups of `points` = N + 1 per quantity); ‖H F²‖ per readout and the
    chord slack factor δ²/8 e^{‖F‖δ}."""

    W: np.ndarray
    starts: np.ndarray
    points: int
    curv: np.ndarray
    slack: float


_SUP_CACHE: dict[bytes, _SupGrid] = {}


def _sup_grid(abstract: LTI, mode: Mode, length: float) -> _SupGrid:
    key = mode.G.tobytes() + abstract.A.tobytes() + abstract.B.tobytes() + np.float64(length).tobytes()
    hit = _SUP_CACHE.get(key)
    if hit is not None:
        return hit
    F = mode_matrix(abstract, mode)
    H = _readouts(abstract, mode)
    norm_F = float(np.linalg.norm(F, 2))
    curv = [float(np.linalg.norm(h @ F @ F, 2)) for h in H]
    N = 1 if not any(curv) or length <= 0 else int(min(SUP_POINTS, max(1, np.ceil(length * norm_F / SUP_GRID))))
    E = expm(F * (length / N))
    stack = [np.eye(F.shape[0])]
    for _ in range(N):
        stack.append(E @ stack[-1])
    blocks = [np.eye(F.shape[0])] + H
    W = np.vstack([b @ e for b in blocks for e in stack])
    sizes = [b.shape[0] for b in blocks for _ in stack]
    delta = length / N
    if len(_SUP_CACHE) > 64:
        _SUP_CACHE.clear()
    hit = _SUP_CACHE[key] = _SupGrid(W, np.cumsum([0] + sizes[:-1]), N + 1, np.array(curv),
                                     delta ** 2 / 8 * float(np.exp(norm_F * delta)))
    return hit


def segment_sups(abstract: LTI, mode: Mode, xi0: np.ndarray, length: float) -> np.ndarray:
    """Rigorous upper bounds on sup over [0, length] of ‖H ξ(s)‖ for the readouts (dû/dt, x̂, û), ξ(s) =
    e^{Fs} ξ0; xi0 may be one state or rows of states (one per segment of the same mode and length).

    On a grid of N sub-intervals of width δ the curve r(s) = H ξ(s) is within δ²/8 sup‖r''‖ of its chords and
    ‖·‖ is convex, so sup ‖r‖ ≤ max_j ‖r(s_j)‖ + δ²/8 ‖H F²‖ e^{‖F‖δ} max_j ‖ξ(s_j)‖ (exact when H F² = 0, as
    for every time profile: there N = 1)."""
    g = _sup_grid(abstract, mode, length)
    xi = np.atleast_2d(xi0)
    v = xi @ g.W.T                                               # (rows, every ξ(s_j) and H ξ(s_j))
    top = np.sqrt(np.add.reduceat(v * v, g.starts, axis=1).reshape(len(xi), -1, g.points).max(axis=2))
    return top[:, 1:] + g.curv * (g.slack * top[:, :1])         # per readout: max_j ‖H ξ(s_j)‖ + slack


def interval_bound(abstract: LTI, segments: list[Segment]) -> IntervalBound | None:
    """The IntervalBound over the segments (t_{k−1}, t_k] of one step; None if there are none."""
    out = None
    for seg in segments:
        s = segment_sups(abstract, seg.mode, np.concatenate([seg.xhat0, seg.mode.u0, seg.mode.u1]), seg.t1 - seg.t0)[0]
        b = IntervalBound(float(s[0]), float(s[1]), float(s[2]))
        out = b if out is None else out.join(b)
    return out


def mode_matrix(abstract: LTI, mode: Mode) -> np.ndarray:
    """F with ξ' = F ξ for ξ = (x̂, w0, w1) in one mode."""
    nr, mr = abstract.n, abstract.m
    F = np.zeros((nr + 2 * mr, nr + 2 * mr))
    F[:nr, :nr] = abstract.A + abstract.B @ mode.G
    F[:nr, nr:nr + mr] = abstract.B
    F[nr:nr + mr, nr + mr:] = np.eye(mr)
    return F


class AbstractRollout:
    """Steps the abstract closed loop forward in time, recording segments and events."""

    def __init__(self, abstract: LTI, controller: Controller, t0: float, xhat0: np.ndarray,
                 governor: Governor | None = None) -> None:
        self.sys, self.ctl, self.governor = abstract, controller, governor
        self.t, self.xhat = float(t0), np.asarray(xhat0, dtype=float).copy()
        self.t0 = self.t
        self.grid = StepGrid(self.t0, governor.step) if governor is not None else None   # the planner's steps
        self.key = controller.region(self.t, self.xhat)
        self.mode = controller.mode(self.key, self.t)      # the applied law (the intent's while d = 0)
        if governor is not None:
            governor.retune(self.t, self.mode)
            self.mode = governor.applied_mode(self.mode, self.t)
        self.events_seen = 0
        self._cache: dict[tuple[bytes, float], np.ndarray] = {}
        self._F: dict[bytes, np.ndarray] = {}             # mode_matrix by G: a mode's F depends on G only

    def _expm(self, F: np.ndarray, dt: float) -> np.ndarray:
        """expm(F dt), cached: sampled runs ask for the same step again and again."""
        key = (F.tobytes(), dt)
        out = self._cache.get(key)
        if out is None:
            if len(self._cache) > 256:
                self._cache.clear()
            out = self._cache[key] = expm(F * dt)
        return out

    def resume(self, t: float, xi: np.ndarray) -> None:
        """Continue from ξ = (x̂, w0, w1) at t inside the current mode (after a caller advanced it exactly)."""
        nr, mr = self.sys.n, self.sys.m
        self.t, self.xhat = float(t), xi[:nr].copy()
        self.mode = Mode(self.mode.G, xi[nr:nr + mr].copy(), xi[nr + mr:].copy())

    @property
    def uhat(self) -> np.ndarray:
        """û(t⁺)."""
        return self.mode.value(self.xhat)

    def rate(self) -> np.ndarray:
        """dû/dt(t⁺) = G x̂' + u1 within the current mode."""
        m = self.mode
        return m.G @ (self.sys.A @ self.xhat + self.sys.B @ self.uhat) + m.u1

    def advance(self, t_end: float) -> tuple[list[Segment], list[Event]]:
        """Integrate exactly to t_end; returns the segments covered and the events on the way.

        With a spreading governor every planner step t0 + k h on the way is an event too: the release
        of the withheld rest (a jump when the margin allows, then the ramp)."""
        g = self.governor
        if g is None or self.grid is None or not g.spreading:      # (the grid is set with the governor)
            return self._advance(t_end)
        segments: list[Segment] = []
        events: list[Event] = []
        while self.t < t_end:
            t_grid = self.grid.time_of(self.grid.next_index(self.t))
            s, e = self._advance(min(t_grid, t_end))
            segments += s
            events += e
            if self.t == t_grid:
                intent, u_minus = g.intent_mode(self.mode, self.t), self.uhat
                g.release(self.t, intent)
                self.mode = g.applied_mode(intent, self.t)
                if is_jump(u_minus, self.uhat):
                    events.append(Event(self.t, self.xhat.copy(), u_minus, self.uhat, "governor releases withheld input"))
        return segments, events

    def _advance(self, t_end: float) -> tuple[list[Segment], list[Event]]:
        segments: list[Segment] = []
        events: list[Event] = []
        nr, mr = self.sys.n, self.sys.m
        while self.t < t_end:
            F = self._F.get(key := self.mode.G.tobytes())
            if F is None:
                if len(self._F) > 256:
                    self._F.clear()
                F = self._F[key] = mode_matrix(self.sys, self.mode)
            xi0 = np.concatenate([self.xhat, self.mode.u0, self.mode.u1])
            t_knot = self.ctl.next_time_event(self.t)
            hit = self._first_crossing(F, xi0, min(t_end, t_knot) - self.t)
            if hit is not None:
                t_new = self.t + hit[0]
            else:
                t_new = t_knot if t_knot <= t_end else t_end
            xi = self._expm(F, t_new - self.t) @ xi0
            segments.append(Segment(self.t, t_new, self.mode, self.xhat.copy()))
            xhat_new = xi[:nr]
            u_minus = self.mode.G @ xhat_new + xi[nr:nr + mr]
            self.t, self.xhat = t_new, xhat_new
            if hit is None and t_new != t_knot:      # reached t_end inside the mode: re-anchor it
                self.mode = Mode(self.mode.G, xi[nr:nr + mr], xi[nr + mr:])
                continue
            if hit is not None:
                surface, new_key = hit[1], hit[2]
                xhat_new[surface.component] = surface.threshold   # exactly on the surface
                cause = f"x̂[{surface.component}] crosses {surface.threshold:g}"
            else:
                new_key = self.ctl.region(t_new, xhat_new)
                cause = f"profile knot at t = {t_new:g}"
            self._switch(new_key, hit, u_minus)
            events.append(Event(self.t, self.xhat.copy(), u_minus, self.uhat, cause))
            self.events_seen += 1
            if self.events_seen > MAX_EVENTS:
                raise GaasError(f"more than {MAX_EVENTS} controller switches by t = {self.t:g}: "
                                "the abstract controller chatters (Zeno behaviour)")
        return segments, events

    def _switch(self, new_key: int, hit: tuple | None, u_minus: np.ndarray) -> None:
        self.key = new_key
        self.mode = self.ctl.mode(new_key, self.t)
        g = self.governor
        if g is not None:                                   # the intent's jump goes through the governor
            intent = self.mode
            intent_minus = u_minus + g.withheld(self.t)
            if is_jump(intent_minus, intent.value(self.xhat)):
                g.jump(self.t, intent.value(self.xhat) - u_minus, intent)
            else:                                           # a new mode without a jump: its own ramp room
                g.retune(self.t, intent)
            self.mode = g.applied_mode(intent, self.t)
        if hit is None:
            return
        surface = hit[1]
        # Sliding check: in the new region the flow must leave the surface on the new side.
        flow = (self.sys.A @ self.xhat + self.sys.B @ self.uhat)[surface.component]
        into_above = new_key == surface.above
        if (flow < 0 and into_above) or (flow > 0 and not into_above):
            raise GaasError(f"the abstract controller slides on x̂[{surface.component}] = {surface.threshold:g} "
                            f"at t = {self.t:g}: both regions push the state back onto the surface")

    def _first_crossing(self, F: np.ndarray, xi0: np.ndarray, horizon: float):
        """(dt, surface, new region) of the first surface crossing within (0, horizon], or None."""
        surfaces = self.ctl.surfaces(self.key)
        if not surfaces or horizon <= 0:
            return None
        nr = self.sys.n
        # Scan in steps over which x̂ changes by at most ~5 % (‖Â + B̂G‖ h ≤ 0.05), then bracket and refine.
        rate = float(np.abs(F[:nr, :nr]).sum(axis=1).max())
        steps = max(1, int(np.ceil(horizon * rate / 0.05)))
        h = horizon / steps
        step = self._expm(F, h)

        def g(xi: np.ndarray, s: Surface) -> float:
            return float(xi[s.component] - s.threshold)

        xi, s_a = xi0, 0.0
        while s_a < horizon * (1 - 1e-15):
            xi_b = step @ xi
            s_b = min(s_a + h, horizon)
            best = None
            for surf in surfaces:
                ga, gb = g(xi, surf), g(xi_b, surf)
                if ga == 0 and s_a == 0:
                    continue   # starting on the surface after a switch
                if ga * gb <= 0 and gb != ga:
                    root = brentq(lambda s: g(expm(F * (s - s_a)) @ xi, surf), s_a, s_b,
                                  xtol=4 * np.finfo(float).eps * max(1.0, abs(self.t) + s_b), rtol=4 * np.finfo(float).eps)
                    new = surf.below if ga > 0 else surf.above
                    if best is None or root < best[0]:
                        best = (root, surf, new)
            if best is not None:
                return best
            xi, s_a = xi_b, s_b
        return None
