"""Two matrix functions a run needs (exp, null space), in numpy alone (the generalized symmetric eigenvalues
of (A, M) are certificate.Metric's, through its equilibrated factor).

Importing scipy.linalg adds to every process's start-up CPU (scipy 1.16 pulls numpy.testing, numpy.f2py and
numpy.random in through its array-API layer; BENCHMARKS.md, Start-up), and every process of `gaas launch`
(the launcher and the three nodes) needs only these: verification, the step bounds, the exact zero-order
hold and the rollouts. Synthesis, LQR and the continuous-time reference still use scipy (imported there);
the root finder is core/roots.py. tests/core/test_linalg.py checks them against scipy.
"""

from __future__ import annotations

import math

import numpy as np

# Padé coefficients b_j of the [m/m] approximant of exp and the largest ‖A‖₁ θ_m for which it is accurate
# to double precision without scaling (Higham, "The scaling and squaring method for the matrix exponential
# revisited", SIAM J. Matrix Anal. Appl. 26(4), 2005, Table 2.3 and eq. (2.1)); scipy's expm starts from
# the same method.
_PADE = {
    3: (120.0, 60.0, 12.0, 1.0),
    5: (30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0),
    7: (17297280.0, 8648640.0, 1995840.0, 277200.0, 25200.0, 1512.0, 56.0, 1.0),
    9: (17643225600.0, 8821612800.0, 2075673600.0, 302702400.0, 30270240.0, 2162160.0, 110880.0, 3960.0,
        90.0, 1.0),
    13: (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
         129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
         960960.0, 16380.0, 182.0, 1.0),
}
_THETA = {3: 1.495585217958292e-2, 5: 2.539398330063230e-1, 7: 9.504178996162932e-1, 9: 2.097847961257068}
_THETA_13 = 4.25       # Al-Mohy and Higham 2009, Table 3.1 (5.37 in Higham 2005 with ‖A‖ itself)


def _pade(A: np.ndarray, m: int) -> np.ndarray:
    """r_m(A) = (V − U)⁻¹ (V + U), U the odd and V the even part of the Padé numerator."""
    b, n = _PADE[m], A.shape[0]
    I = np.eye(n)
    A2 = A @ A
    if m < 13:
        powers = [I, A2]
        for _ in range(2, m // 2 + 1):
            powers.append(powers[-1] @ A2)
        U = A @ sum(b[2 * j + 1] * P for j, P in enumerate(powers))
        V = sum(b[2 * j] * P for j, P in enumerate(powers))
    else:
        A4 = A2 @ A2
        A6 = A4 @ A2
        U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * I)
        V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * I
    return np.linalg.solve(V - U, V + U)


def expm(A: np.ndarray) -> np.ndarray:
    """e^A of a real square matrix: scaling and squaring with the Padé approximant, degree and scaling chosen
    from ‖A^k‖^{1/k} (Al-Mohy and Higham, "A new scaling and squaring algorithm for the matrix exponential",
    SIAM J. Matrix Anal. Appl. 31(3), 2009, Alg. 3.1 without the ℓ correction, as scipy's expm): ‖A‖ alone
    over-scales a non-normal A (a rollout's ramp block is nilpotent), and every needless squaring costs
    accuracy (case study 1's switching times: BENCHMARKS.md, Offline simulation)."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expm: expected a square matrix, got shape {A.shape}")
    if A.size == 0:
        return np.zeros_like(A)
    if not np.all(np.isfinite(A)):
        raise ValueError("expm: the matrix has a non-finite entry")
    upper, lower = not np.tril(A, -1).any(), not np.triu(A, 1).any()
    if upper and lower:                                  # diagonal
        return np.diag(np.exp(np.diag(A)))
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    d4, d6 = _root_norm(A4, 4), _root_norm(A6, 6)
    eta1 = max(d4, d6)
    for m in (3, 5):
        if eta1 <= _THETA[m]:
            return _pade(A, m)
    A8 = A4 @ A4
    d8 = _root_norm(A8, 8)
    eta3 = max(d6, d8)
    for m in (7, 9):
        if eta3 <= _THETA[m]:
            return _pade(A, m)
    eta5 = min(eta3, max(d8, _root_norm(A4 @ A6, 10)))
    s = max(0, math.ceil(math.log2(eta5 / _THETA_13))) if eta5 > 0 else 0
    X = _pade(A / 2.0 ** s, 13)
    if not (upper or lower):
        for _ in range(s):
            X = X @ X
        return X
    # Triangular: diagonal and first off-diagonal recomputed exactly after each squaring (Al-Mohy and
    # Higham 2009, Code Fragment 2.1; as scipy), e.g. a rollout's mode matrix.
    d, off = np.diag(A), np.diag(A, 1 if upper else -1)
    np.fill_diagonal(X, np.exp(d / 2.0 ** s))
    for i in range(s - 1, -1, -1):
        X = X @ X
        np.fill_diagonal(X, np.exp(d / 2.0 ** i))
        band = _exp_divided(d / 2.0 ** i) * (off / 2.0 ** i)
        np.fill_diagonal(X[:-1, 1:] if upper else X[1:, :-1], band)
    return np.triu(X) if upper else np.tril(X)


def _exp_divided(x: np.ndarray) -> np.ndarray:
    """(e^{x_{j+1}} − e^{x_j}) / (x_{j+1} − x_j), e^{x_j} where they are equal (Higham, Functions of Matrices,
    eq. 10.42: the off-diagonal of the exponential of a 2×2 triangular block)."""
    ex = np.exp(x)
    num, den = np.diff(ex), np.diff(x)
    same = den == 0.0
    return np.where(same, ex[:-1], num / np.where(same, 1.0, den))


def _root_norm(P: np.ndarray, k: int) -> float:
    """‖P‖₁^{1/k} for P = A^k."""
    return float(np.linalg.norm(P, 1)) ** (1.0 / k)


def null_space(A: np.ndarray, rcond: float | None = None) -> np.ndarray:
    """An orthonormal basis of ker A from the SVD (columns), as scipy.linalg.null_space: singular values at or
    below rcond·σ_max count as zero (rcond default: machine epsilon × max(shape))."""
    A = np.asarray(A, dtype=float)
    u, s, vh = np.linalg.svd(A, full_matrices=True)
    if rcond is None:
        rcond = np.finfo(float).eps * max(A.shape)
    rank = int(np.sum(s > np.amax(s, initial=0.0) * rcond))
    return vh[rank:, :].T.conj()
