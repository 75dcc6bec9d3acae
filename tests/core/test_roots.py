"""core/roots.brentq returns what scipy.optimize.brentq returns, to the last bit (it replaces it in a run)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq as scipy_brentq

from gaas_ros.core.roots import brentq


def _cases():
    rng = np.random.default_rng(7)
    for _ in range(300):
        c = rng.normal(size=4)
        root = rng.uniform(-1, 1)
        f = (lambda x, c=c, r=root: (x - r) * (c[0] ** 2 + 0.1 + c[1] * (x - r) ** 2) + c[2] * (x - r) ** 3)  # noqa: E731
        if f(-1.5) * f(1.5) < 0:
            yield f, -1.5, 1.5
    for _ in range(100):                    # a component of exp(F s) ξ crossing a threshold, as rollout.py does
        F = rng.normal(size=(3, 3))
        xi = rng.normal(size=3)
        s = np.linspace(0, 1, 41)
        g = np.array([(expm(F * t) @ xi)[0] for t in s])
        cross = np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]
        thr = 0.0
        if cross.size == 0:
            thr, cross = float(np.mean(g[:2])), np.array([0])
            if np.sign(g[0] - thr) == np.sign(g[1] - thr):
                continue
        a, b = s[cross[0]], s[cross[0] + 1]
        yield (lambda t, F=F, xi=xi, thr=thr: float((expm(F * t) @ xi)[0] - thr)), a, b
    yield np.cos, 0.0, 3.0
    yield (lambda x: x), 0.0, 1.0                  # a root at an end


@pytest.mark.parametrize("tol", [(2e-12, 8.881784197001252e-16), (4 * 2.220446049250313e-16 * 7.0, 4 * 2.220446049250313e-16)])
@pytest.mark.slow
def test_brentq_equals_scipy_to_the_bit(tol):
    n = 0
    for f, a, b in _cases():
        assert brentq(f, a, b, *tol) == scipy_brentq(f, a, b, xtol=tol[0], rtol=tol[1])
        n += 1
    assert n > 200


def test_brentq_refuses_a_bracket_without_a_sign_change():
    with pytest.raises(ValueError, match="same sign"):
        brentq(lambda x: x * x + 1, -1.0, 1.0)
