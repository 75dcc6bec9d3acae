"""Offline simulation: exact event location, case studies 1 and 2, sampled mode, saturation."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaas_ros.core import certificate as cf
from gaas_ros.core.baseline import baseline_certificate, baseline_epsilon, baseline_rbar_max
from gaas_ros.core.controllers import PiecewiseGain, constant, ramp_then_hold
from gaas_ros.core.relation import Relation
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.simulation import Initial, SimOptions, simulate, zoh
from gaas_ros.core.verification import verify

from paths import CONFIG


def _case1():
    return PiecewiseGain(1, 1, [10, 20, 30], [0.004, 0.002, 0.0013, 0.001])


def test_switching_times_are_located_to_machine_precision(paper_problem, paper_cert):
    res = simulate(Relation(paper_problem, paper_cert, 0.1), _case1(), Initial(np.array([40.0, 0.0]), np.array([40.1])),
                   SimOptions(duration=1200, output_step=1.0))
    # x̂' = −k x̂ piecewise: crossing times are known in closed form.
    t30 = np.log(40.1 / 30) / 0.001
    t20 = t30 + np.log(30 / 20) / 0.0013
    t10 = t20 + np.log(20 / 10) / 0.002
    times = [j.t for j in res.jumps]
    np.testing.assert_allclose(times, [t30, t20, t10], rtol=1e-13)
    np.testing.assert_allclose([j.delta[0] for j in res.jumps],
                               [-(0.0013 - 0.001) * 30, -(0.002 - 0.0013) * 20, -(0.004 - 0.002) * 10], atol=1e-14)


def test_case_study_1_keeps_epsilon_and_every_jump_passes():
    sc = load_scenario(CONFIG / "case_study_1.yaml")
    relation = sc.resolve().relation
    problem = relation.problem
    x0, xh0, _ = sc.initial_state()
    res = simulate(relation, sc.controller, Initial(x0, xh0), sc.simulation)
    s = res.summary()
    assert s["jumps"] == 3 and s["jumps_apriori_failed"] == 0 and s["jumps_measured_failed"] == 0
    assert s["max_output_error"] <= 0.5 and s["max_V"] <= 0.5
    assert s["max_input_norm"] <= problem.input_bound
    assert s["rbar_violations"] == 0
    assert all(j.v_plus <= 0.5 for j in res.jumps)


def test_continuous_mode_matches_an_independent_integrator(paper_problem, paper_cert):
    """Between events the expm solution equals a tight RK solution of the same loop."""
    ctl = ramp_then_hold(1, 0.02, 50)
    res = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, Initial(np.array([40.0, 0.0]), np.array([40.1])),
                   SimOptions(duration=40, output_step=0.5))

    def rhs(t, z):
        x, xh = z[:2], z[2:]
        uh = np.array([0.02 * t])
        u = cf.interface_input(paper_cert, x, xh, uh)
        return np.concatenate([paper_problem.concrete.A @ x + paper_problem.concrete.B @ u, uh])

    sol = solve_ivp(rhs, (0, 40), [40.0, 0.0, 40.1], t_eval=res.t, rtol=1e-11, atol=1e-12, method="DOP853")
    np.testing.assert_allclose(res.x, sol.y[:2].T, atol=1e-7)


def test_sampled_mode_is_the_exact_zoh_recursion(paper_problem, paper_cert):
    h = 0.1
    ctl = constant(1, [0.03])
    res = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, Initial(np.array([1.0, 0.0]), np.array([1.2])),
                   SimOptions(duration=5, mode="sampled", step=h))
    x = np.array([1.0, 0.0])
    for k in range(len(res.t) - 1):
        u = cf.interface_input(paper_cert, x, res.xhat[k], res.uhat[k])
        np.testing.assert_allclose(res.u[k], u, atol=1e-12)
        sol = solve_ivp(lambda t, z: paper_problem.concrete.A @ z + paper_problem.concrete.B @ u, (0, h), x,
                        rtol=1e-12, atol=1e-13, method="DOP853")
        x = sol.y[:, -1]
        np.testing.assert_allclose(res.x[k + 1], x, atol=1e-9)
    # the abstract side is exact: x̂(t) = 1.2 + 0.03 t
    np.testing.assert_allclose(res.xhat[:, 0], 1.2 + 0.03 * res.t, atol=1e-12)


def test_sampled_mode_converges_to_continuous(paper_problem, paper_cert):
    init = Initial(np.array([40.0, 0.0]), np.array([40.1]))
    ctl = ramp_then_hold(1, 0.02, 50)
    cont = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, init, SimOptions(duration=20, output_step=0.5))
    errs = []
    for h in (0.1, 0.01):
        samp = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, init,
                        SimOptions(duration=20, mode="sampled", step=h))
        errs.append(abs(samp.x[-1] - cont.x[-1]).max())
    assert errs[1] < errs[0] / 5


def test_case_study_2_gaas_keeps_epsilon_baseline_does_not():
    sc = load_scenario(CONFIG / "case_study_2.yaml")
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    x0, xh0, _ = sc.initial_state()
    init = Initial(x0, xh0)
    g = simulate(relation, sc.controller, init, sc.simulation)
    cert_b = baseline_certificate(problem, cert)
    np.testing.assert_allclose(cert_b.S, 0)
    rmax_b = baseline_rbar_max(problem, cert_b)
    b = simulate(Relation(problem, cert_b, rmax_b), sc.controller, init, sc.simulation, "baseline")
    assert g.output_error.max() <= 0.5 < b.output_error.max()
    # The baseline's own bound cannot certify ε = 0.5 for ‖û‖ ≤ 1 (paper: no 0.5-AAS relation).
    assert baseline_epsilon(problem, cert_b) > 0.5
    assert not verify(problem, cert_b, rbar_max=rmax_b).passed
    assert verify(problem, cert, rbar_max=rmax).passed
    # Baseline R minimises ‖M^{1/2}(BR − PB̂)‖: closed form for one input column.
    M = cert.M
    assert cf.rbar2(problem, cert_b) == pytest.approx(np.sqrt(M[0, 0] - M[0, 1] ** 2 / M[1, 1]), rel=1e-6)


def test_saturation_is_applied_and_reported(paper_problem, paper_cert):
    """Starting far outside the sublevel set, u_g exceeds b; with saturation u stays at b."""
    init = Initial(np.array([5.0, 0.0]), np.array([0.0]))
    ctl = constant(1, [0.0])
    free = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, init, SimOptions(duration=5, output_step=0.1))
    assert np.linalg.norm(free.u, axis=1).max() > paper_problem.input_bound
    for mode in ("continuous", "sampled"):
        sat = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, init,
                       SimOptions(duration=5, output_step=0.1, mode=mode, saturate=True))
        assert np.linalg.norm(sat.u, axis=1).max() <= paper_problem.input_bound * (1 + 1e-12)
        assert sat.summary()["saturated_samples"] > 0


def test_sampled_saturation_equals_the_step_by_step_loop(paper_problem, paper_cert):
    """u_g clipped for a while, then not: the block fast path must not start from a clipped u_k
    (it once did and returned a trajectory off by 0.03 after the clipping ended)."""
    init = Initial(np.array([5.0, 0.0]), np.array([0.0]))
    h = 0.1
    sat = simulate(Relation(paper_problem, paper_cert, 0.1), constant(1, [0.0]), init,
                   SimOptions(duration=20, mode="sampled", step=h, saturate=True))
    Phi, Gam = zoh(paper_problem.concrete.A, paper_problem.concrete.B, h)
    x, xs = init.x.copy(), []
    for _ in range(sat.t.size):
        xs.append(x)
        u, _ = cf.saturate(cf.interface_input(paper_cert, x, np.zeros(1), np.zeros(1)), paper_problem.input_bound)
        x = Phi @ x + Gam @ u
    assert 0 < sat.summary()["saturated_samples"] < sat.t.size
    np.testing.assert_allclose(sat.x, np.array(xs), atol=1e-12)


@pytest.mark.parametrize("scenario", ["case_study_1.yaml", "case_study_2.yaml"])
def test_sampled_blocks_judged_at_once_equal_the_monitor_step_by_step(scenario, monkeypatch):
    """Sampled mode judges a block of jump-free steps at once (RelationMonitor.block); without it every step
    goes through RelationMonitor.step. Both give the same samples, V_g, ‖y − ŷ‖, r̄ and counts."""
    from gaas_ros.core.monitor import RelationMonitor

    sc = load_scenario(CONFIG / scenario)
    relation = sc.resolve().relation
    x0, xh0, _ = sc.initial_state()
    opts = SimOptions(duration=min(sc.simulation.duration, 200.0), mode="sampled", step=sc.simulation.step)
    calls = []
    block = RelationMonitor.block
    monkeypatch.setattr(RelationMonitor, "block", lambda self, *a: calls.append(1) or block(self, *a))
    fast = simulate(relation, sc.controller, Initial(x0, xh0), opts)
    assert calls, "no block was judged at once: the test compares nothing"
    monkeypatch.setattr(RelationMonitor, "block", lambda self, *a: None)
    slow = simulate(relation, sc.controller, Initial(x0, xh0), opts)
    for name in ("t", "x", "xhat", "uhat", "u", "V", "output_error", "rbar", "rate", "rate_sup", "saturated"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), rtol=1e-12, atol=1e-12, err_msg=name)
    assert fast.monitor == slow.monitor and fast.summary() == slow.summary()
