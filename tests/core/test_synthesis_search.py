"""The a1 search (`_refine` in core/synthesis.py) against a fine grid: never worse than the grid by more
than 1 %, on objectives that are not unimodal, with the real SDP and on pure functions of a1."""

import math

import numpy as np
import pytest

from bench.synthesis import random_problem       # the bench's family, so the test and the bench agree
from gaas_ros.core import synthesis
from gaas_ros.core.synthesis import SynthesisOptions, _refine, synthesize


PLATEAU_COST = 8     # SDPs the plateau's two edges may add to the refinement's (bisection to A1_XATOL from the
                     # nearest evaluated a1 beyond each edge)


def _search(f, lo=0.01, hi=10.0, grid=5, refine=7):
    """_refine on a pure function of a1: (best value, number of evaluations)."""
    seen: dict[float, float] = {}

    def score(a1: float) -> float:
        if a1 not in seen:
            seen[a1] = f(a1)
        return seen[a1]

    _refine(score, [float(a) for a in np.geomspace(lo, hi, grid)], refine)
    return max(seen.values()), len(seen)


def _grid(f, lo=0.01, hi=10.0, k=40):
    return max(f(float(a)) for a in np.geomspace(lo, hi, k))


def cliff(a1: float) -> float:
    """Rises with a1 up to 0.61, then collapses: the shape of the bench's n = 2 objective."""
    return 30 * a1 if a1 < 0.61 else 0.1 / a1


def two_peaks(a1: float) -> float:
    """A peak at a1 = 0.05 (value 1) and a 3 % higher one at a1 = 2.4, each about a decade wide."""
    z = math.log(a1)
    return max(math.exp(-(z - math.log(0.05)) ** 2 / 2), 1.03 * math.exp(-(z - math.log(2.4)) ** 2 / 2))


@pytest.mark.parametrize("f", [cliff, two_peaks], ids=["cliff", "two peaks"])
def test_the_search_reaches_the_fine_grid_on_a_non_unimodal_objective(f):
    best, evaluations = _search(f)
    assert evaluations <= 12                        # 40/12: the grid solves more than 3× as many SDPs
    assert best >= 0.99 * _grid(f)


def test_every_near_best_local_maximum_is_refined():
    # The coarse grid sees the higher peak lower than the other one (0.985 against 0.993, within 5 %):
    # refining only the grid's best would stop at 1.0.
    values = [two_peaks(float(a)) for a in np.geomspace(0.01, 10.0, 5)]
    assert values.index(max(values)) != 3
    best, _ = _search(two_peaks)
    assert best > 1.02


def test_the_search_stops_at_an_unbounded_value():
    best, evaluations = _search(lambda a1: math.inf if a1 > 1 else a1)
    assert best == math.inf and evaluations == 5


@pytest.mark.slow
def test_with_the_sdp_the_search_matches_the_40_point_grid_at_the_cliff():
    """Bench family n = 2 (seed 0): the rate rises with a1 until the W bound stops holding the optimum
    near a1 = 0.61, then collapses by two orders of magnitude. Every solve must be trusted."""
    problem = random_problem(2, 0)
    ours = synthesize(problem, SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=5, a1_refine=7, solver="clarabel"))
    grid = synthesize(problem, SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=40, a1_refine=0, solver="clarabel"))
    values = [v for _, v, _ in grid.trace]
    drop = max(range(len(values) - 1), key=lambda i: values[i] / values[i + 1])
    assert values[drop] > 10 * values[drop + 1]      # the grid sees the cliff
    assert len(ours.trace) <= 12 + PLATEAU_COST
    assert ours.objective_value >= 0.99 * grid.objective_value
    assert ours.verification.passed
    assert not any("untrusted" in s for _, _, s in ours.trace + grid.trace)


def test_cliffs_anywhere_in_the_range_are_followed_to_their_edge():
    """A linear rise to a cliff (a drop by 100×) at 200 positions across the range: bisecting the cliff's
    half of a bracket finds the edge within the budget. (Bisecting the larger half, on a tie the higher
    end, fell below 0.99× the grid at 59 of these 200 edges, to 0.861×.) What is left is the budget's
    resolution: 7 halvings of a coarse step leave the edge known to about 1.4 % in a1."""
    ratios = []
    for edge in np.geomspace(0.012, 9.5, 200):
        f = lambda a1, e=edge: 30 * a1 if a1 < e else 0.3 * e * e / a1  # noqa: E731
        best, evaluations = _search(f)
        assert evaluations <= 12
        ratios.append(best / _grid(f))
    assert min(ratios) >= 0.98
    assert sum(r >= 0.99 for r in ratios) >= 0.95 * len(ratios)


@pytest.mark.slow
def test_with_scs_the_search_matches_the_40_point_grid():
    """Bench family n = 2 (seed 0) with SCS, which stops short of "optimal" at most a1 (core/sdp.py): only
    the solves it calls optimal steer the search, and it is not worse than the 40-point grid of the same
    solver. Every returned certificate passes `verify`."""
    problem = random_problem(2, 0)
    ours = synthesize(problem, SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=5, a1_refine=7, solver="scs"))
    grid = synthesize(problem, SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=40, a1_refine=0, solver="scs"))
    assert len(ours.trace) <= 12 + PLATEAU_COST
    assert ours.verification.passed and grid.verification.passed
    assert ours.objective_value >= 0.99 * grid.objective_value
    assert 2 * ours.solves <= grid.solves          # SDP counts, the plateau's edges included: half the grid's


def test_the_ceiling_bounds_every_larger_a1_and_saves_sdps():
    """The feasible set shrinks as a1 grows, so the SDP's rate at the lowest a1, scaled by a1/a0, bounds the
    rate at every a1 (core/synthesis.py, the ceiling): checked on a 40-point scan of the real SDP; the search
    skips the grid values below it and still matches the scan."""
    problem = random_problem(2, 0)
    scan = synthesize(problem, SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=40, a1_refine=0, solver="clarabel"))
    (a0, r0, _), rest = scan.trace[0], scan.trace[1:]
    assert not any(s.startswith("not solved") for _, _, s in scan.trace)     # a scan solves every value
    assert all(v is None or v <= r0 * a1 / a0 * (1 + 1e-3) for a1, v, _ in rest)
    assert max(v / (r0 * a1 / a0) for a1, v, _ in rest if v is not None) > 0.99   # and it is tight (rate ∝ a1)
    ours = synthesize(problem, SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=5, a1_refine=7, solver="clarabel"))
    skipped = [v for _, v, s in ours.trace if s.startswith("not solved")]
    assert skipped and all(v is None for v in skipped)
    assert ours.objective_value >= 0.99 * scan.objective_value


def test_a_contradicted_ceiling_skips_nothing(monkeypatch):
    """A wrong SDP rate at the lowest a1 (here a tenth of the true one) is contradicted by the values above
    it; the search then solves every grid value and finds what it finds without the ceiling."""
    problem = random_problem(2, 0)
    options = SynthesisOptions(a1_range=(0.01, 10.0), a1_grid=5, a1_refine=7, solver="clarabel")
    honest = synthesize(problem, options)
    solve_at = synthesis._solve_at

    def wrong_at_a0(problem, sel, a1, opt, search):
        pt = solve_at(problem, sel, a1, opt, search)
        if a1 == 0.01 and pt.anchor is not None:
            pt.anchor /= 10
        return pt

    monkeypatch.setattr(synthesis, "_solve_at", wrong_at_a0)
    fooled = synthesize(problem, options)
    assert not any(s.startswith("not solved") for _, _, s in fooled.trace)
    assert fooled.objective_value >= 0.99 * honest.objective_value
