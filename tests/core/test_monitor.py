"""The per-step relation check (core/monitor.py), the interval's worst case (core/rollout.interval_bound) and the
measured governor margin (core/governor.py), offline. Scenarios: tests/data/ (tests/data/generate.py)."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla

from gaas_ros.core import certificate as cf
from gaas_ros.core.errors import InputError
from gaas_ros.core.governor import Governor, GovernorOptions
from gaas_ros.core.monitor import RelationMonitor
from gaas_ros.core.relation import Relation
from gaas_ros.core.rollout import AbstractRollout, IntervalBound, interval_bound, mode_matrix
from gaas_ros.core.scenario import load_scenario, parse_scenario
from gaas_ros.core.simulation import Initial, simulate
from gaas_ros.core.systems import zoh

from paths import CONFIG, ROOT

DATA = ROOT / "tests" / "data"
RATE = 0.04864351807625827          # step_commands' rate bound (tests/data/generate.py)


def offline(path, **options):
    sc = load_scenario(path)
    relation = sc.resolve().relation
    opts = dataclasses.replace(sc.simulation, **options)
    return simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), opts,
                    governor=sc.governor), sc


def test_ramp_and_jumps_counts():
    """The campaign's run: a ramp at 2.1× the rate bound for 5 s (r̄ > r̄max on every one of its 500 intervals
    and at t0) and 6 jumps, 3 too large. None of the ramp is taken for an undeclared jump."""
    res, _ = offline(DATA / "ramp_and_jumps.yaml")
    m, s = res.monitor, res.summary()
    assert (m["steps"], m["jumps"], m["jumps_failed"], m["undeclared_jumps"]) == (801, 6, 3, 0)
    assert m["rbar_violations"] == s["rbar_violations"] == 501
    assert s["jumps_apriori_failed"] == 3 and s["jumps_apriori_passed"] == 3
    assert s["max_rate"] == pytest.approx(2.1 * RATE, rel=1e-12)


@pytest.mark.parametrize("factor", [3.0, 4.5])
@pytest.mark.parametrize("mode", ["sampled", "continuous"])
def test_a_burst_between_samples_is_an_rbar_violation(factor, mode):
    """2 ms bursts inside every 0.1 s step: the samples see dû/dt = 0, the interval's sup sees factor × the
    rate bound, so each of the 40 steps with a burst is an r̄ violation."""
    name = f"bursts_{str(factor).replace('.', '_')}x.yaml"
    res, _ = offline(DATA / name, mode=mode, output_step=0.1)
    s = res.summary()
    if mode == "sampled":
        assert res.rate.max() == 0.0                 # invisible at the samples
        assert s["rbar_violations"] == 40
    else:                                            # the knots are events: recorded, judged pointwise
        assert s["rbar_violations"] > 0
    assert s["max_rate"] == pytest.approx(factor * RATE, rel=1e-9)
    assert s["max_rbar"] == pytest.approx(factor * res.rbar_max, rel=1e-9)


@pytest.mark.slow
def test_the_interval_bound_is_rigorous_and_tight_for_a_gain_controller():
    """Case study 1's piecewise gain: sup ‖dû/dt‖ over each step ≥ its dense samples, and within 1e-6."""
    sc = load_scenario(CONFIG / "case_study_1.yaml")
    a = sc.problem.abstract
    ro = AbstractRollout(a, sc.controller, 0.0, sc.initial.xhat)
    for k in range(1, 200):
        segs, _ = ro.advance(0.1 * k)
        b = interval_bound(a, segs)
        dense = []
        for seg in segs:
            F = mode_matrix(a, seg.mode)
            xi0 = np.concatenate([seg.xhat0, seg.mode.u0, seg.mode.u1])
            for s in np.linspace(0.0, seg.t1 - seg.t0, 101):
                xi = sla.expm(F * s) @ xi0
                xh, uh = xi[:a.n], seg.mode.G @ xi[:a.n] + xi[a.n:a.n + a.m]
                dense.append((np.linalg.norm(seg.mode.G @ (a.A @ xh + a.B @ uh) + xi[a.n + a.m:]),
                              np.linalg.norm(xh), np.linalg.norm(uh)))
        worst = np.max(dense, axis=0)
        got = np.array([b.rate, b.xhat, b.uhat])
        assert np.all(got >= worst * (1 - 1e-12)) and np.all(got <= worst * (1 + 1e-6) + 1e-15), (k, got, worst)


def test_an_undeclared_jump_is_caught_and_checked(paper_problem, paper_cert):
    """û changes by 0.5 between two samples with no declared jump and dû/dt = 0: one undeclared jump,
    checked (and failed) as a jump at t_k; declared, the same change is a jump and nothing undeclared."""
    for declared in (False, True):
        mon = RelationMonitor(Relation(paper_problem, paper_cert, 0.1), 0.1)
        x, xh, zero = np.zeros(2), np.zeros(1), np.zeros(1)
        mon.step(0.0, x, xh, zero, zero, None, [])
        jumps = [(0.05, zero, zero + 0.5, xh)] if declared else []
        r = mon.step(0.1, mon.x_at(0.1), xh, zero + 0.5, zero, IntervalBound(0.0, 0.0, 0.5), jumps)
        assert mon.count["undeclared_jumps"] == (0 if declared else 1)
        assert mon.count["jumps"] == 1 and mon.count["jumps_failed"] == 1
        assert any("violates Cor. 4.3" in f.text for f in r.findings)


def dense_governed(sc, per_step=12):
    """Our own replay of the governed ZOH loop with V_g between samples: the abstract side exactly (matrix
    exponential per segment), x(t_k + s) = Φ(s) x_k + Γ(s) u_k, the governor fed the V_g(t_k) it measures live."""
    relation = sc.resolve().relation
    problem, cert = relation.problem, relation.cert
    c, a = problem.concrete, problem.abstract
    h, t0 = sc.simulation.step, sc.initial.t0
    x, xh0, uh0 = sc.initial_state()
    gov = Governor(relation, h, sc.governor, t0, cf.simulation_function(cert, x, xh0, uh0))
    ro = AbstractRollout(a, sc.controller, t0, xh0, gov)
    u = cf.interface_input(cert, x, ro.xhat, ro.uhat)
    V, xs = [], [x]
    for k in range(int(round(sc.simulation.duration / h))):
        tk = t0 + k * h
        gov.observe(tk, cf.simulation_function(cert, x, ro.xhat, ro.uhat))
        segs, _ = ro.advance(t0 + (k + 1) * h)
        for seg in segs:
            F = mode_matrix(a, seg.mode)
            xi0 = np.concatenate([seg.xhat0, seg.mode.u0, seg.mode.u1])
            for s in np.linspace(seg.t0, seg.t1, per_step):
                xi = sla.expm(F * (s - seg.t0)) @ xi0
                xhat, uhat = xi[:a.n], seg.mode.G @ xi[:a.n] + xi[a.n:a.n + a.m]
                Phi, Gam = zoh(c.A, c.B, s - tk)
                V.append(cf.simulation_function(cert, Phi @ x + Gam @ u, xhat, uhat))
        Phi, Gam = zoh(c.A, c.B, h)
        x = Phi @ x + Gam @ u
        xs.append(x)
        u = cf.interface_input(cert, x, ro.xhat, ro.uhat)
    return np.array(V), np.array(xs), gov


@pytest.mark.slow
def test_the_measured_margin_keeps_epsilon_on_a_fast_plant():
    """a1·h = 0.25, jump fraction 1, margin measured: V_g ≤ ε at every sample and between them (dense ZOH),
    no jump fails a-priori or measured, and our replay is the simulator's run."""
    sc = load_scenario(DATA / "fast_plant.yaml")
    relation = sc.resolve().relation
    problem, cert = relation.problem, relation.cert
    assert cert.a1 * sc.simulation.step >= 0.2 and sc.governor == GovernorOptions("spread", "measured", 1.0)
    res, _ = offline(DATA / "fast_plant.yaml")
    s = res.summary()
    assert s["max_V"] <= problem.epsilon and s["jumps_apriori_failed"] == s["jumps_measured_failed"] == 0
    assert s["jumps_limited"] == 2 and s["releases"] > 10
    V, xs, gov = dense_governed(sc)
    np.testing.assert_allclose(xs, res.x, atol=1e-9)
    assert V.max() <= problem.epsilon, V.max()
    assert gov.measured_allowance(sc.simulation.duration) > 0


def test_the_measured_margin_never_affords_more_than_the_measurement():
    """The governor's allowance is the smaller of the a-priori one and the one from the measured V_g(t_k): a
    high measurement closes it even where the a-priori ω leaves room; a low one does not widen it."""
    sc = load_scenario(DATA / "fast_plant.yaml")
    relation = sc.resolve().relation
    problem, cert = relation.problem, relation.cert
    gov = Governor(relation, 0.01, sc.governor, 0.0, 0.0)
    apriori = problem.epsilon - gov.monitor.omega(0.105)
    gov.observe(0.1, 0.45)                                          # V_g(t_k) far above ω(t_k)
    assert gov.measured_allowance(0.105) < 0.05 < apriori
    wanted = np.array([-1.0])
    applied = gov.jump(0.105, wanted, sc.controller.mode(2, 0.105))
    assert cf.jump_size(cert, applied) <= max(gov.measured_allowance(0.105), 0.0) + 1e-12
    gov.observe(0.11, 0.0)                                          # a low measurement: still ≤ a-priori
    applied = gov.jump(0.115, wanted, sc.controller.mode(2, 0.115))
    assert cf.jump_size(cert, applied) <= problem.epsilon - gov.monitor.checks[-1].omega + 1e-12


def test_a_step_the_measured_margin_cannot_govern_is_refused():
    """The fast plant with the whole drift budget: the held loop settles above ε between samples, so the
    measured margin is refused with the reason (`gaas simulate` exits 2)."""
    import yaml

    data = yaml.safe_load((DATA / "fast_plant.yaml").read_text())
    data["budget"] = {"rbar_max": 0.125 * 50}                     # a1 ε / 2
    sc = parse_scenario(data)
    relation = sc.resolve().relation
    with pytest.raises(InputError, match="cannot be governed soundly at the step h = 0.01 s: the held loop settles"):
        simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), sc.simulation,
                 governor=sc.governor)
    # the a-priori margin is not refused (its jump fraction comes from the sampled-data certificate)
    simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]),
             dataclasses.replace(sc.simulation, duration=0.2), governor=GovernorOptions("spread", "apriori"))


def test_rbar_leaves_out_a_term_whose_coefficient_is_zero():
    from gaas_ros.core import certificate as cf

    assert cf.rbar(0.0, 1.0, 2.0, np.inf, 3.0, 4.0) == 11.0                 # 0 · ∞ does not enter: r̄1 = 0
    assert np.isinf(cf.rbar(0.5, 1.0, 2.0, np.inf, 3.0, 4.0))                # r̄1 > 0: not bounded
    rows = cf.rbar(0.0, 1.0, 2.0, np.array([np.inf, 1.0]), np.array([1.0, 2.0]), np.array([0.5, 0.0]))
    assert rows.tolist() == [2.0, 2.0]


def test_one_verdict_names_each_violation():
    from gaas_ros.core.monitor import violations

    assert violations(0.5, 0.4, 0.3, 0, 0, 0.5, 0.5) == []
    assert violations(0.5, 0.5000001, 0.3, 0, 0) == ["ε = 0.5 exceeded (max V_g 0.5000001, max ‖y − ŷ‖ 0.3)"]
    assert violations(0.5, 0.1, 0.6, 0, 0)[0].startswith("ε = 0.5 exceeded")
    assert violations(0.5, 0.1, 0.1, 2, 3) == ["2 jumps failed Cor. 4.3", "r̄ > r̄max at 3 steps"]
    assert violations(0.5, 0.1, 0.1, 0, 0, 0.6, 0.5) == ["‖u‖ = 0.6 > b = 0.5"]
