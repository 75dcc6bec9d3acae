"""Concrete and abstract LTI systems (eqs. linear-concrete and linear-abstract)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .errors import InputError
from .linalg import expm


def as_matrix(value: object, name: str, shape: tuple[int | None, int | None] = (None, None)) -> np.ndarray:
    """Return `value` as a finite 2-D float array, or raise InputError naming `name`."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a matrix of numbers, got {value!r}") from exc
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    elif arr.ndim == 1:
        arr = arr.reshape(1, -1) if shape[0] == 1 else arr.reshape(-1, 1)
    if arr.ndim != 2:
        raise InputError(f"{name}: expected a 2-D matrix, got an array with {arr.ndim} dimensions")
    for axis, want in enumerate(shape):
        if want is not None and arr.shape[axis] != want:
            raise InputError(f"{name}: expected shape {_shape(shape)}, got {arr.shape[0]}x{arr.shape[1]}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: all entries must be finite, got {arr.tolist()}")
    return arr


def as_vector(value: object, name: str, size: int | None = None) -> np.ndarray:
    """Return `value` as a finite 1-D float array of length `size`."""
    try:
        arr = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a vector of numbers, got {value!r}") from exc
    if size is not None and arr.size != size:
        raise InputError(f"{name}: expected {size} entries, got {arr.size}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: all entries must be finite, got {arr.tolist()}")
    return arr


def as_positive(value: object, name: str, allow_zero: bool = False) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected a number, got {value!r}") from exc
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise InputError(f"{name}: expected a finite {'non-negative' if allow_zero else 'positive'} number, got {x}")
    return x


def _shape(shape: tuple[int | None, int | None]) -> str:
    return "x".join("?" if s is None else str(s) for s in shape)


@dataclass(frozen=True)
class LTI:
    """x' = A x + B u, y = C x (continuous time)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    name: str = "system"

    def __post_init__(self) -> None:
        A = as_matrix(self.A, f"{self.name}.A")
        if A.size == 0:
            raise InputError(f"{self.name}.A: expected at least one state, got an empty matrix")
        n = A.shape[0]
        if A.shape != (n, n):
            raise InputError(f"{self.name}.A: expected a square matrix, got {A.shape[0]}x{A.shape[1]}")
        B = as_matrix(self.B, f"{self.name}.B", (n, None))
        C = as_matrix(self.C, f"{self.name}.C", (None, n))
        if B.shape[1] == 0 or C.shape[0] == 0:
            key, what = ("B", "input (column)") if B.shape[1] == 0 else ("C", "output (row)")
            raise InputError(f"{self.name}.{key}: expected at least one {what}, got an empty matrix")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", C)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def m(self) -> int:
        return self.B.shape[1]

    @property
    def p(self) -> int:
        return self.C.shape[0]


@dataclass(frozen=True)
class Disturbance:
    """The declared mismatch: the plant is x' = A x + B u + E w with ‖w(t)‖ ≤ bound (docs/robustness.md);
    `noise` bounds the error ‖ν‖ of each measurement of x (the residual test of the assumption monitor)."""

    E: np.ndarray
    bound: float
    noise: float = 0.0

    def checked(self, n: int) -> Disturbance:
        E = as_matrix(self.E, "disturbance.E", (n, None))
        if E.shape[1] == 0:
            raise InputError("disturbance.E: expected at least one column, got an empty matrix")
        return Disturbance(E, as_positive(self.bound, "disturbance.bound", allow_zero=True),
                           as_positive(self.noise, "disturbance.noise", allow_zero=True))

    @property
    def n_w(self) -> int:
        return self.E.shape[1]


@dataclass(frozen=True)
class Problem:
    """A concrete system, its abstraction, the precision ε and the input bound b (U ⊇ B_m(b)).

    `xhat_max` and `uhat_max` bound ‖x̂‖ and ‖û‖ on the abstract domain; they are needed
    only where Q x̂, R û or r̄1, r̄2 enter a bound (eq. input constraint, Thm 4.2 (i)).
    """

    concrete: LTI
    abstract: LTI
    epsilon: float
    input_bound: float
    xhat_max: float | None = None
    uhat_max: float | None = None
    disturbance: Disturbance | None = None   # None: the plant is its model (w = 0)

    def __post_init__(self) -> None:
        c, a = self.concrete, self.abstract
        if a.n > c.n:
            raise InputError(f"abstract.A: the abstract state dimension n_r={a.n} exceeds the concrete n={c.n}")
        if a.m > c.m:
            raise InputError(f"abstract.B: the abstract input dimension m_r={a.m} exceeds the concrete m={c.m}")
        if a.p != c.p:
            raise InputError(
                f"abstract.C: output dimension must equal the concrete one; "
                f"concrete.C is {c.p}x{c.n}, abstract.C is {a.p}x{a.n}"
            )
        object.__setattr__(self, "epsilon", as_positive(self.epsilon, "epsilon"))
        object.__setattr__(self, "input_bound", as_positive(self.input_bound, "input_bound"))
        for key in ("xhat_max", "uhat_max"):
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, as_positive(value, f"abstract_bounds.{key}", allow_zero=True))
        if self.disturbance is not None:
            object.__setattr__(self, "disturbance", self.disturbance.checked(c.n))

    @property
    def w_bar(self) -> float:
        """w̄, the declared bound on ‖w‖ (0 without a disturbance)."""
        return self.disturbance.bound if self.disturbance is not None else 0.0

    def with_epsilon(self, epsilon: float) -> Problem:
        """The same problem with precision ε (synthesis may certify a smaller ε than asked)."""
        return dataclasses.replace(self, epsilon=epsilon)

    def with_disturbance_bound(self, bound: float) -> Problem:
        """The same problem with w̄ = bound (E the declared one, or I when none is declared)."""
        d = self.disturbance or Disturbance(np.eye(self.concrete.n), 0.0)
        return dataclasses.replace(self, disturbance=dataclasses.replace(d, bound=bound))


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization: x(t+h) = Φ x(t) + Γ u."""
    n, m = B.shape
    E = np.zeros((n + m, n + m))
    E[:n, :n], E[:n, n:] = A, B
    X = expm(E * h)
    return X[:n, :n], X[:n, n:]
