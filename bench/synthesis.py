"""Time to a verified certificate: the a1 search (5-point log grid + Brent) against a 40-point grid,
same systems, solver by solver; for n = 50 one SDP alone (a whole certificate takes too long here)."""

from __future__ import annotations

import numpy as np

from gaas_ros.core.selection import select
from gaas_ros.core.synthesis import SynthesisOptions, _Search, _solve_at, synthesize
from gaas_ros.core.systems import LTI, Problem

from .common import Row, timed

TARGET = "≥ 5× the grid; n = 50 < 30 s; n = 100 completes"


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
    runs = [(2, "CLARABEL"), (10, "CLARABEL"), (2, "SCS")] + ([] if quick else [(25, "CLARABEL")])
    for n, solver in runs:
        problem = random_problem(n)
        ours = SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=5, a1_refine=12, solver=solver.lower())
        grid = SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=40, a1_refine=0, solver=solver.lower())
        try:
            (a, ta), (g, tg) = timed(lambda: synthesize(problem, ours)), timed(lambda: synthesize(problem, grid))
        except Exception as exc:  # report, do not hide: a benchmark prints what it measured
            rows.append(Row(f"synthesis n = {n} ({solver})", f"failed: {exc}"[:160], "-", "-", TARGET))
            continue
        print(f"<!-- synthesis n = {n} {solver}: {ta:.1f} s + grid {tg:.1f} s -->", flush=True)
        rows.append(Row(f"synthesis n = {n}, m = n_r = {max(1, n // 2)} ({solver})",
                        f"{ta:.2f} s, {len(a.trace)} a1 values, {a.solves} SDPs, rate {a.objective_value:.4g}",
                        f"40-point grid: {tg:.2f} s, {g.solves} SDPs, rate {g.objective_value:.4g}",
                        f"{tg / ta:.1f}× faster", TARGET))
    if not quick:
        problem = random_problem(50)
        search = _Search()
        pt, t = timed(lambda: _solve_at(problem, select(problem), 1.0, SynthesisOptions(solver="clarabel"), search))
        rows.append(Row("synthesis n = 50, m = n_r = 25 (CLARABEL): one SDP at a1 = 1 only",
                        f"{t:.1f} s for {search.solves} SDP(s), {pt.status}", "-", "-", TARGET))
    return rows
