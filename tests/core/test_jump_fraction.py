"""One jump fraction, live and offline (core/jumps.py, core/monitor.py, core/governor.jump_fraction).

Under the zero-order hold at step h the loop keeps V_g ≤ ε only for jumps that use at most the fraction f of
the Corollary's allowance that h was certified for (docs/sampled_data.md §1). The monitor judges every jump
against that f in sampled mode (as the interface node does live) and against f = 1 in continuous mode; the
governor admits jumps at the same f. The system: a DC motor (A = [[0, 1], [0, −10]], B = [0; 5], C = [1 0])
refined from an integrator, certificate from core.synthesis.synthesize, h* from core.sampled.max_step at
f = 0.5, V_g checked between samples on the exact ZOH solution (test_sampled.dense_run)."""

import numpy as np
import pytest

from gaas_ros.core import certificate as cf
from gaas_ros.core.controllers import Profile
from gaas_ros.core.errors import InputError
from gaas_ros.core.governor import GovernorOptions, jump_fraction
from gaas_ros.core.jumps import JumpMonitor
from gaas_ros.core.monitor import RelationMonitor
from gaas_ros.core.relation import Relation
from gaas_ros.core.sampled import max_step, sampled_certificate
from gaas_ros.core.simulation import Initial, SimOptions, simulate
from gaas_ros.core.synthesis import SynthesisOptions, synthesize
from gaas_ros.core.systems import LTI, Problem
from gaas_ros.core.verification import verify

from test_sampled import dense_run, in_sampled_class

F = 0.5                  # the jump fraction h* is certified for (gaas max-step's default)
DRIFT = 0.5              # synthesis.drift_fraction: r̄max = 0.5 a1 ε / 2, the other half of ε for jumps


@pytest.fixture(scope="module")
def motor():
    """(problem, certificate, r̄max, h*) of the DC motor at ε = 0.02, b = 5, ‖û‖ ≤ 1."""
    concrete = LTI(np.array([[0.0, 1.0], [0.0, -10.0]]), np.array([[0.0], [5.0]]), np.array([[1.0, 0.0]]), "concrete")
    abstract = LTI(np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)), "abstract")
    problem = Problem(concrete, abstract, 0.02, 5.0, uhat_max=1.0)
    cert = synthesize(problem, SynthesisOptions(drift_fraction=DRIFT)).certificate
    rmax = DRIFT * cert.a1 * problem.epsilon / 2
    assert verify(problem, cert, rbar_max=rmax).passed
    m = max_step(Relation(problem, cert, rmax), 0.0, F)
    assert m.h_star is not None and m.at_h_star.holds and m.at_h_star.jump_fraction_certified >= F
    assert m.at_h_star.jump_gain > 1          # a jump keeps acting in open loop until the next sample
    return problem, cert, rmax, m.h_star


def right_after_a_sample(h, k=1):
    return (k + 1e-3) * h


def jumps_at(times_and_sizes, r3):
    """A profile û (scalar) that jumps by size/r̄3 (‖M^½Sδ‖ = size, S δ along S) at each time, from 0."""
    knots, u = [(0.0, [0.0])], 0.0
    for t, size in times_and_sizes:
        knots.append((t, [u]))
        u += size / r3
        knots.append((t, [u]))
    return Profile(1, 1, knots)


def corollary_allowance(cert, eps, rmax, t):
    """ε − ω(τ⁻) of the continuous Corollary (f = 1) for a run from e = 0 (V_g(t0) = 0) without earlier jumps."""
    return eps - JumpMonitor(cert, eps, rmax, 0.0, 0.0).omega(t)


def test_a_jump_at_099_of_the_allowance_right_after_a_sample_fails_under_zoh_and_passes_in_continuous_time(motor):
    """The campaign's case: 0.99 × the Corollary's allowance just after a sample. Under ZOH at h* (certified for
    f = 0.5) it breaks ε by the next sample and the monitor counts it failed at f; with u = u_g
    applied continuously the Corollary holds, V_g stays ≤ ε and the same jump passes."""
    problem, cert, rmax, h = motor
    eps, r3 = problem.epsilon, cf.rbar3(cert)
    tau = right_after_a_sample(h)
    ctl = jumps_at([(tau, 0.99 * corollary_allowance(cert, eps, rmax, tau))], r3)
    x0, xh0 = np.zeros(2), np.zeros(1)
    for gov in (GovernorOptions("off", jump_fraction=F), GovernorOptions("off")):   # given, and `auto` at h*
        s, V, _ = dense_run(problem, cert, ctl, x0, xh0, h, 40 * h, rmax, per_step=32, governor=gov)
        assert V.max() > 1.02 * eps                       # the jump is not covered: ε is broken
        (j,) = s.jumps
        assert j.fraction == pytest.approx(F, abs=1e-3) and j.fraction >= F   # auto: f*(h*) ≥ 0.5, to max_step's tol
        assert j.size / (eps - j.omega) == pytest.approx(0.99, rel=1e-9)
        assert j.allowance == pytest.approx(j.fraction * (eps - j.omega), rel=1e-12)
        assert not j.apriori_ok and s.summary()["jumps_apriori_failed"] == 1 == s.monitor["jumps_failed"]
        assert s.summary()["monitor_jump_fraction"] == j.fraction == j.to_dict()["fraction"]
    cont = simulate(Relation(problem, cert, rmax), ctl, Initial(x0, xh0), SimOptions(duration=40 * h, mode="continuous",
                    output_step=h / 32, step=h), governor=GovernorOptions("off", jump_fraction=F))
    (j,) = cont.jumps
    assert j.fraction == 1.0 and j.apriori_ok and cont.summary()["jumps_apriori_failed"] == 0
    assert cont.V.max() <= eps and cont.output_error.max() <= eps


def test_the_failure_names_the_fraction_and_why(motor):
    problem, cert, rmax, h = motor
    eps, r3 = problem.epsilon, cf.rbar3(cert)
    mon = RelationMonitor(Relation(problem, cert, rmax), h, jump_fraction=F)
    x, xh, zero = np.zeros(2), np.zeros(1), np.zeros(1)
    mon.step(0.0, x, xh, zero, zero, None, [])
    tau = right_after_a_sample(h, 0)                               # inside the first step (0, h]
    size = 0.6 * corollary_allowance(cert, eps, rmax, tau)         # within f = 1, beyond f = 0.5
    up = zero + size / r3
    r = mon.step(h, mon.x_at(h), xh, up, zero, None, [(tau, zero, up, xh)])
    (text,) = [f.text for f in r.findings if "violates" in f.text]
    assert "at jump fraction f = 0.5" in text and "0.6 of the Corollary's allowance" in text
    assert "docs/sampled_data.md" in text
    assert f"h = {h:g} s" in text and mon.summary()["jump_fraction"] == F and mon.count["jumps_failed"] == 1
    full = RelationMonitor(Relation(problem, cert, rmax), h)       # the continuous Corollary: f = 1 by default
    full.step(0.0, x, xh, zero, zero, None, [])
    full.step(h, full.x_at(h), xh, up, zero, None, [(tau, zero, up, xh)])
    assert full.count["jumps_failed"] == 0 and full.checks[0].fraction == 1.0
    with pytest.raises(InputError):
        RelationMonitor(Relation(problem, cert, rmax), h, jump_fraction=1.5)


def test_a_burst_is_judged_on_the_chain_with_s_over_f(motor):
    """Each jump of a burst within f (ε − ω(τ⁻)) with ω raised by each size (f = 1's chain) adds up to 0.99 of
    the allowance and breaks ε under ZOH, like one jump of that size. The monitor raises ω_f by size / f, as
    the sampled certificate's class (S11) and the governor do, so only the first jump passes."""
    problem, cert, rmax, h = motor
    eps, r3 = problem.epsilon, cf.rbar3(cert)
    chain = JumpMonitor(cert, eps, rmax, 0.0, 0.0)                 # ω raised by size
    burst = []
    for i in range(7):
        t = right_after_a_sample(h) + i * 1e-3 * h
        size = 0.499 * (eps - chain.omega(t))
        chain.check(t, np.array([size / r3]))
        burst.append((t, size))
    assert sum(s for _, s in burst) >= 0.98 * corollary_allowance(cert, eps, rmax, burst[0][0])
    s, V, _ = dense_run(problem, cert, jumps_at(burst, r3), np.zeros(2), np.zeros(1), h, 40 * h, rmax, per_step=32,
                        governor=GovernorOptions("off", jump_fraction=F))
    assert V.max() > 1.02 * eps
    assert [j.apriori_ok for j in s.jumps] == [True] + [False] * 6
    assert not in_sampled_class(cert, eps, rmax, 0.0, s.jumps[:2], F)   # the certificate's own class agrees
    assert in_sampled_class(cert, eps, rmax, 0.0, s.jumps[:1], F)


@pytest.mark.parametrize("fraction", [F, 1.0])
def test_the_governor_keeps_to_its_fraction_between_samples(motor, fraction):
    """The controller asks for a jump of twice the allowance right after a sample, and back 50 steps later.
    Governed at f = 0.5 (spread), the ZOH loop at h* keeps V_g ≤ ε at and between samples, every jump it makes
    is in the certified class and passes the monitor at the same f. At f = 1 (the continuous Corollary's room,
    not certified at h*) the governor's own first jump breaks ε between samples: the fraction is what keeps it."""
    problem, cert, rmax, h = motor
    eps, r3 = problem.epsilon, cf.rbar3(cert)
    tau = right_after_a_sample(h)
    wanted = 2 * corollary_allowance(cert, eps, rmax, tau) / r3
    assert wanted <= problem.uhat_max                               # inside the abstract domain
    ctl = Profile(1, 1, [(0.0, [0.0]), (tau, [0.0]), (tau, [wanted]), (tau + 50 * h, [wanted]),
                         (tau + 50 * h, [0.0])])
    gov = GovernorOptions("spread", "apriori", fraction)
    s, V, err = dense_run(problem, cert, ctl, np.zeros(2), np.zeros(1), h, 120 * h, rmax, per_step=32, governor=gov)
    summary = s.summary()
    assert summary["jump_fraction"] == fraction == summary["monitor_jump_fraction"]
    assert summary["jumps_limited"] >= 2 and summary["jumps_apriori_failed"] == 0
    assert all(j.size <= fraction * (eps - j.omega) for j in s.jumps)
    if fraction == F:
        assert V.max() <= eps and err.max() <= eps
        assert in_sampled_class(cert, eps, rmax, 0.0, s.jumps, F)
        assert s.uhat[-1, 0] == pytest.approx(0.0, abs=1e-12)      # the intent was reached and left again
    else:
        assert V.max() > 1.02 * eps


def test_one_place_decides_the_fraction_of_a_run(motor):
    """core/governor.jump_fraction: the given number; `auto` (governor on or off) the largest f certified at h,
    capped at 1, or 1 with a note where h certifies none; the measured margin 1. The monitor of a sampled run
    and the governor take it; a continuous run's monitor keeps 1."""
    problem, cert, rmax, h = motor
    relation = Relation(problem, cert, rmax)
    best = sampled_certificate(relation, h, 0.0).jump_fraction_certified
    assert jump_fraction(relation, h, GovernorOptions("off", jump_fraction=0.3), 0.0) == (0.3, "given")
    for policy in ("off", "spread"):
        f, how = jump_fraction(relation, h, GovernorOptions(policy), 0.0)
        assert f == pytest.approx(best) and "largest" in how
    f, how = jump_fraction(relation, 1e3 * h, GovernorOptions("off"), 0.0)
    assert f == 1.0 and "admits no jumps" in how
    assert jump_fraction(relation, h, GovernorOptions("spread", "measured"), 0.0)[0] == 1.0
    # governor off with the measured margin: nothing is measured, so `auto` decides
    assert jump_fraction(relation, h, GovernorOptions("off", "measured"), 0.0)[0] == pytest.approx(best)
    ctl = Profile(1, 1, [(0.0, [0.0])])
    for mode, want in (("sampled", best), ("continuous", 1.0)):
        res = simulate(relation, ctl, Initial(np.zeros(2), np.zeros(1)),
                       SimOptions(duration=2 * h, mode=mode, step=h, output_step=h),
                       governor=GovernorOptions("spread"))
        assert res.monitor["jump_fraction"] == pytest.approx(want)
        assert res.governor["jump_fraction"] == pytest.approx(best)     # the planner's f does not depend on the mode
