"""The Corollary read literally is unsound for bursts of jumps; the propagated ω is not."""

import numpy as np
import pytest

from gaas_ros.core.controllers import Profile
from gaas_ros.core.jumps import JumpMonitor
from gaas_ros.core.relation import Relation
from gaas_ros.core.simulation import Initial, SimOptions, simulate
from gaas_ros.core import certificate as cf

E0 = [0.0, -0.1946]          # V_g = 0.4
DELTA, N, GAP = 0.0482, 30, 1e-3


def burst() -> Profile:
    knots = [(0.0, [0.0])]
    for j in range(1, N + 1):
        knots += [(j * GAP, [DELTA * (j - 1)]), (j * GAP, [DELTA * j])]
    return Profile(1, 1, knots)


def test_each_jump_is_below_the_papers_allowance(paper_cert):
    assert DELTA < 0.0486
    assert cf.jump_size(paper_cert, np.array([DELTA])) < 0.1


@pytest.mark.slow
def test_literal_check_passes_all_propagated_rejects_the_second(paper_problem, paper_cert):
    res = simulate(Relation(paper_problem, paper_cert, 0.1), burst(), Initial(np.array(E0), np.zeros(1)),
                   SimOptions(duration=20.0, output_step=1e-3))
    jumps = res.jumps
    assert len(jumps) == N
    assert res.V[0] == pytest.approx(0.4, abs=1e-4)
    assert all(j.literal_ok for j in jumps)
    assert jumps[0].apriori_ok and not jumps[1].apriori_ok
    assert all(not j.apriori_ok for j in jumps[1:])
    assert jumps[1].v_plus == pytest.approx(0.597, abs=1e-3)
    assert res.V.max() == pytest.approx(3.3, abs=0.05)
    assert res.output_error.max() == pytest.approx(0.70, abs=0.01)
    assert res.output_error.max() > paper_problem.epsilon
    s = res.summary()
    assert s["jumps_literal_passed"] == N and s["jumps_apriori_failed"] == N - 1


def test_propagated_bound_is_a_true_upper_bound(paper_problem, paper_cert):
    """Between and at jumps the measured V_g(τ⁻) never exceeds the propagated ω(τ⁻)."""
    res = simulate(Relation(paper_problem, paper_cert, 0.1), burst(), Initial(np.array(E0), np.zeros(1)),
                   SimOptions(duration=0.05, output_step=1e-4))
    for j in res.jumps:
        assert j.v_minus <= j.omega + 1e-12
    assert any(j.v_minus > j.omega_literal + 1e-3 for j in res.jumps)   # the literal ω is not a bound


def test_monitor_restarts_from_the_last_jump(paper_cert):
    mon = JumpMonitor(paper_cert, 0.5, 0.1, 0.0, 0.4)
    first = mon.check(1.0, np.array([DELTA]))
    assert first.omega == pytest.approx(0.4)
    expected = cf.decay_bound(1.5, 1.0, 0.4 + first.size, 0.5, 0.1)
    assert mon.omega(1.5) == pytest.approx(expected)
    # Far from the last jump the bound has decayed back to the drift level and jumps pass again.
    assert mon.check(200.0, np.array([DELTA])).apriori_ok
