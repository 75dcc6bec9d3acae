"""The three matrix functions a run needs (exp, null space, generalized symmetric eigenvalues), in numpy alone.

Importing scipy.linalg costs a process about 0.25 s of CPU (scipy 1.16 pulls numpy.testing, numpy.f2py and
numpy.random in through its array-API layer), and every process of `gaas launch` (the launcher and the
three nodes) needs only these: verification, the step bounds, the exact zero-order hold and the rollouts.
Synthesis, LQR and the continuous-time reference still use scipy (imported there); the root finder is
core/roots.py. tests/core/test_linalg.py checks them against scipy.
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
_THETA = {3: 1.495585217958292e-2, 5: 2.539398330063230e-1, 7: 9.504178996162932e-1, 9: 2.097847961257068,
          13: 5.371920351148152}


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
    """e^A of a real square matrix: scaling and squaring with the Padé approximant (Higham 2005, Alg. 2.3)."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expm: expected a square matrix, got shape {A.shape}")
    if A.size == 0:
        return np.zeros_like(A)
    if not np.all(np.isfinite(A)):
        raise ValueError("expm: the matrix has a non-finite entry")
    norm = float(np.linalg.norm(A, 1))
    for m in (3, 5, 7, 9):
        if norm <= _THETA[m]:
            return _pade(A, m)
    s = max(0, math.ceil(math.log2(norm / _THETA[13])))
    X = _pade(A / 2.0 ** s, 13)
    for _ in range(s):
        X = X @ X
    return X


def null_space(A: np.ndarray, rcond: float | None = None) -> np.ndarray:
    """An orthonormal basis of ker A from the SVD (columns), as scipy.linalg.null_space: singular values at or
    below rcond·σ_max count as zero (rcond default: machine epsilon × max(shape))."""
    A = np.asarray(A, dtype=float)
    u, s, vh = np.linalg.svd(A, full_matrices=True)
    if rcond is None:
        rcond = np.finfo(float).eps * max(A.shape)
    rank = int(np.sum(s > np.amax(s, initial=0.0) * rcond))
    return vh[rank:, :].T.conj()


def generalized_eigvalsh(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The eigenvalues λ of a v = λ b v, a symmetric and b symmetric positive definite, ascending (as
    scipy.linalg.eigh(a, b, eigvals_only=True)): those of L⁻¹ a L⁻ᵀ with b = L Lᵀ. Raises LinAlgError if b
    is not positive definite."""
    L = np.linalg.cholesky(np.asarray(b, dtype=float))
    C = np.linalg.solve(L, np.linalg.solve(L, np.asarray(a, dtype=float)).T)
    return np.linalg.eigvalsh((C + C.T) / 2)
