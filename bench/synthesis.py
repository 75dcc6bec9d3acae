"""Time to a verified certificate: the a1 search (coarse complete grid + bisection around every near-best
local maximum) against a 40-point grid, same systems, solver by solver, in the same process; for n = 50
a single SDP (one a1 value), whose certificate is verified like any other."""

from __future__ import annotations

import numpy as np

from gaas_ros.core.selection import select
from gaas_ros.core.synthesis import SynthesisOptions, _Search, _solve_at, synthesize
from gaas_ros.core.systems import LTI, Problem

from .common import Row, timed

RANGE = (0.01, 10.0)
OURS = dict(a1_range=RANGE, a1_grid=5, a1_refine=7)        # at most 12 a1 values
GRID = dict(a1_range=RANGE, a1_grid=40, a1_refine=0)
TARGET = "rate ≥ 0.99× the grid's, ≥ 3× faster"
N25 = 30.0                                                  # s, target for the n = 25 search
N50 = 300.0                                                 # s, stretch goal: a verified n = 50 certificate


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


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def bench(quick: bool) -> list[Row]:
    rows = []
    runs = [(2, "CLARABEL"), (10, "CLARABEL"), (2, "SCS")] + ([] if quick else [(25, "CLARABEL")])
    synthesize(random_problem(2), SynthesisOptions(a1_range=RANGE, a1_grid=2, a1_refine=0))   # warm-up (imports)
    for n, solver in runs:
        problem = random_problem(n)
        ours = SynthesisOptions(**OURS, solver=solver.lower())
        grid = SynthesisOptions(**GRID, solver=solver.lower())
        # Alternating, in this process: ours, grid, grid, ours for the small families (best time of each);
        # n = 25 once each (the grid alone takes minutes). Results are deterministic, times are not.
        order = (ours, grid) if n > 10 else (ours, grid, grid, ours)
        times: dict[int, list[float]] = {id(ours): [], id(grid): []}
        results = {}
        try:
            for opt in order:
                results[id(opt)], t = timed(lambda: synthesize(problem, opt))
                times[id(opt)].append(t)
        except Exception as exc:  # report, do not hide: a benchmark prints what it measured
            rows.append(Row(f"synthesis n = {n} ({solver})", f"failed: {exc}"[:160], "-", "-", TARGET))
            continue
        a, g = results[id(ours)], results[id(grid)]
        ta, tg = min(times[id(ours)]), min(times[id(grid)])
        rate, speed = a.objective_value / g.objective_value, tg / ta
        untrusted = sum("untrusted" in s for _, _, s in a.trace)
        skipped = sum(s.startswith("not solved") for _, _, s in a.trace)     # below the ceiling (core/synthesis.py)
        print(f"<!-- synthesis n = {n} {solver}: ours {times[id(ours)]} s, grid {times[id(grid)]} s -->", flush=True)
        rows.append(Row(f"synthesis n = {n}, m = n_r = {max(1, n // 2)} ({solver})",
                        f"{ta:.2f} s, {len(a.trace)} a1 values ({skipped} skipped, {untrusted} untrusted), {a.solves} SDPs, "
                        f"rate {a.objective_value:.5g} at a1 = {a.certificate.a1:.4g}",
                        f"40-point grid: {tg:.2f} s, {g.solves} SDPs, rate {g.objective_value:.5g} at a1 = "
                        f"{g.certificate.a1:.4g}",
                        f"rate {rate:.3f}×, {speed:.1f}× faster",
                        f"{TARGET}: {_met(rate >= 0.99 and speed >= 3)}"))
        if n == 25:
            rows.append(Row("synthesis n = 25 (CLARABEL), search time", f"{ta:.1f} s", "-", "-",
                            f"< {N25:g} s: {_met(ta < N25)}"))
    if not quick:
        problem = random_problem(50)
        search = _Search()
        pt, t = timed(lambda: _solve_at(problem, select(problem), 1.0, SynthesisOptions(solver="clarabel"), search))
        verified = not np.isnan(pt.value)
        rows.append(Row("synthesis n = 50, m = n_r = 25 (CLARABEL): one SDP at a1 = 1",
                        f"{t:.1f} s for {search.solves} SDP(s), {pt.status}, "
                        + (f"verified certificate, rate {pt.value:.4g}" if verified else "no verified certificate"),
                        "-", f"a search of {OURS['a1_grid'] + OURS['a1_refine']} a1 values: ≈ "
                        f"{t / search.solves * (OURS['a1_grid'] + OURS['a1_refine']):.0f} s",
                        f"stretch: verified in < {N50:g} s: {_met(verified and t < N50)} (one a1, not a search)"))
    return rows
