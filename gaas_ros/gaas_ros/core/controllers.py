"""Abstract controllers: û as a function of (t, x̂). Each is piecewise affine and reports its jumps.

On every segment between events, û = G x̂ + u0 + u1 (t − t_start) (a `Mode`), so the closed
loop is linear there and is integrated exactly with the matrix exponential.
"""

from __future__ import annotations

import bisect
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError
from .systems import as_matrix, as_vector


@dataclass(frozen=True)
class Mode:
    """û = G x̂ + u0 + u1 (t − t_start) on one segment."""

    G: np.ndarray
    u0: np.ndarray
    u1: np.ndarray

    def value(self, xhat: np.ndarray, s: float = 0.0) -> np.ndarray:
        return self.G @ xhat + self.u0 + self.u1 * s


@dataclass(frozen=True)
class Surface:
    """A switching surface x̂[component] = threshold, crossed into region `below` or `above`."""

    component: int
    threshold: float
    below: int
    above: int


class Controller(ABC):
    """An abstract controller for an abstract system with n_r states and m_r inputs."""

    kind: str

    def __init__(self, nr: int, mr: int) -> None:
        self.nr, self.mr = nr, mr

    @abstractmethod
    def region(self, t: float, xhat: np.ndarray) -> int:
        """The region (mode key) in force just after time t at state x̂."""

    @abstractmethod
    def mode(self, key: int, t: float) -> Mode:
        """The affine law of region `key`, written relative to the segment start t."""

    def surfaces(self, key: int) -> list[Surface]:
        """State-dependent switching surfaces that bound region `key`."""
        return []

    def next_time_event(self, t: float) -> float:
        """The first time-triggered event strictly after t (inf if none)."""
        return np.inf

    def value(self, t: float, xhat: np.ndarray) -> np.ndarray:
        """û(t⁺) at x̂."""
        return self.mode(self.region(t, xhat), t).value(xhat)

    @abstractmethod
    def describe(self) -> dict[str, object]:
        """A JSON-ready description."""


class PiecewiseGain(Controller):
    """û = −k̂(x̂) x̂ with k̂ constant on intervals of x̂[component] (the paper's case study 1).

    thresholds θ_1 < … < θ_k split the line into k+1 regions [θ_i, θ_{i+1}); gains[i] holds on region i.
    """

    kind = "piecewise_gain"

    def __init__(self, nr: int, mr: int, thresholds: list[float], gains: list[object], component: int = 0,
                 where: str = "controller") -> None:
        super().__init__(nr, mr)
        th = [float(v) for v in as_vector(thresholds, f"{where}.thresholds")]
        if any(b <= a for a, b in zip(th, th[1:])):
            raise InputError(f"{where}.thresholds: must be strictly increasing, got {th}")
        if len(gains) != len(th) + 1:
            raise InputError(f"{where}.gains: {len(th)} thresholds need {len(th) + 1} gains, got {len(gains)}")
        if not 0 <= component < nr:
            raise InputError(f"{where}.component: expected an index in [0, {nr}), got {component}")
        self.thresholds, self.component = th, int(component)
        self.gains = [self._gain(g, f"{where}.gains[{i}]") for i, g in enumerate(gains)]

    def _gain(self, g: Any, where: str) -> np.ndarray:       # (as read from YAML)
        if not isinstance(g, (list, tuple)) and np.ndim(g) == 0:   # (np.ndim fails on a ragged list)
            if self.nr != self.mr:
                raise InputError(f"{where}: a scalar gain needs n_r = m_r; give a {self.mr}x{self.nr} matrix")
            return float(as_vector(g, where, 1)[0]) * np.eye(self.mr)
        return as_matrix(g, where, (self.mr, self.nr))

    def region(self, t: float, xhat: np.ndarray) -> int:
        return bisect.bisect_right(self.thresholds, float(xhat[self.component]))

    def mode(self, key: int, t: float) -> Mode:
        z = np.zeros(self.mr)
        return Mode(-self.gains[key], z, z)

    def surfaces(self, key: int) -> list[Surface]:
        out = []
        if key > 0:
            out.append(Surface(self.component, self.thresholds[key - 1], key - 1, key))
        if key < len(self.thresholds):
            out.append(Surface(self.component, self.thresholds[key], key, key + 1))
        return out

    def describe(self) -> dict[str, object]:
        return {"type": self.kind, "component": self.component, "thresholds": self.thresholds,
                "gains": [g.tolist() for g in self.gains]}


class Profile(Controller):
    """A piecewise-linear time profile û(t) through knots (t_j, u_j); a repeated time is a jump.

    Before the first knot û holds its value, after the last knot it holds the last value.
    """

    kind = "profile"

    def __init__(self, nr: int, mr: int, knots: list[tuple[float, object]], where: str = "controller") -> None:
        super().__init__(nr, mr)
        if not knots:
            raise InputError(f"{where}.knots: expected at least one knot")
        self.times = [float(as_vector(t, f"{where}.knots[{i}].t", 1)[0]) for i, (t, _) in enumerate(knots)]
        self.values = [as_vector(u, f"{where}.knots[{i}].u", mr) for i, (_, u) in enumerate(knots)]
        for i, (a, b) in enumerate(zip(self.times, self.times[1:])):
            if b < a:
                raise InputError(f"{where}.knots[{i + 1}].t: knot times must not decrease, got {a} then {b}")
            if i + 2 < len(self.times) and self.times[i + 2] == a:
                raise InputError(f"{where}.knots[{i + 2}].t: at most two knots may share a time (a jump)")

    def region(self, t: float, xhat: np.ndarray) -> int:
        return bisect.bisect_right(self.times, t) - 1   # -1: before the first knot

    def mode(self, key: int, t: float) -> Mode:
        z = np.zeros(self.mr)
        G = np.zeros((self.mr, self.nr))
        if key < 0:
            return Mode(G, self.values[0], z)
        if key >= len(self.times) - 1:
            return Mode(G, self.values[-1], z)
        t0, t1 = self.times[key], self.times[key + 1]
        slope = (self.values[key + 1] - self.values[key]) / (t1 - t0)
        return Mode(G, self.values[key] + slope * (t - t0), slope)

    def next_time_event(self, t: float) -> float:
        i = bisect.bisect_right(self.times, t)
        return self.times[i] if i < len(self.times) else np.inf

    def describe(self) -> dict[str, object]:
        return {"type": self.kind, "knots": [[t, u.tolist()] for t, u in zip(self.times, self.values)]}


def ramp_then_hold(nr: int, slope: float, until: float) -> Profile:
    """û = slope·t on [0, until], then slope·until (the paper's case study 2: 0.02 t then 1)."""
    return Profile(nr, 1, [(0.0, [0.0]), (until, [slope * until])])


def constant(nr: int, u: object) -> Profile:
    """û ≡ u."""
    vec = as_vector(u, "controller.u")
    return Profile(nr, vec.size, [(0.0, vec)])
