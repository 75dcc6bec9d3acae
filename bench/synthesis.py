"""Time to a verified certificate: the golden-section a1 search against a 40-point grid, same systems."""

from __future__ import annotations

import numpy as np

from gaas_ros.core.synthesis import SynthesisOptions, synthesize
from gaas_ros.core.systems import LTI, Problem

from .common import Row, timed


def random_problem(n: int, seed: int = 0) -> Problem:
    """Stabilizable, mildly unstable concrete system; stable abstraction with n_r = m_r = n/2, p = 1."""
    rng = np.random.default_rng(seed)
    m = max(1, n // 2)
    nr = max(1, n // 2)
    A = rng.normal(size=(n, n)) / np.sqrt(n)
    A -= max(0.0, np.linalg.eigvals(A).real.max() - 0.3) * np.eye(n)
    L = rng.normal(size=(nr, nr)) / np.sqrt(nr)
    return Problem(LTI(A, rng.normal(size=(n, m)), rng.normal(size=(1, n)), "concrete"),
                   LTI(-L @ L.T - 0.1 * np.eye(nr), rng.normal(size=(nr, min(m, nr))), rng.normal(size=(1, nr)),
                       "abstract"), 1.0, 1e3, xhat_max=1.0, uhat_max=1.0)


def bench(quick: bool) -> list[Row]:
    rows = []
    sizes = (2, 10) if quick else (2, 10, 25)
    for n in sizes:
        problem = random_problem(n)
        ours = SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=8, a1_refine=10)
        grid = SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=40, a1_refine=0)
        try:
            (a, ta), (g, tg) = timed(lambda: synthesize(problem, ours)), timed(lambda: synthesize(problem, grid))
        except Exception as exc:  # report, do not hide: a benchmark prints what it measured
            rows.append(Row(f"synthesis n = {n}", f"failed: {exc}"[:120], "-", "-", "n = 50 < 30 s"))
            continue
        rows.append(Row(f"synthesis n = {n}, m = n_r = {max(1, n // 2)} (Clarabel)",
                        f"{ta:.2f} s, {len(a.trace)} SDPs, rate {a.objective_value:.4g}",
                        f"40-point grid: {tg:.2f} s, 40 SDPs, rate {g.objective_value:.4g}",
                        f"{tg / ta:.1f}× faster", "≥ 5× the grid; n = 50 < 30 s"))
    return rows
