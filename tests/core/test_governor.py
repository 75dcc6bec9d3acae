"""The abstract planner's jump and rate governor (core/governor.py), offline."""

import dataclasses

import numpy as np
import pytest
import yaml

from gaas_ros.core import certificate as cf
from gaas_ros.core.controllers import Profile
from gaas_ros.core.errors import InputError
from gaas_ros.core.governor import GovernorOptions
from gaas_ros.core.relation import Relation
from gaas_ros.core.scenario import load_scenario, parse_scenario
from gaas_ros.core.simulation import Initial, SimOptions, simulate

from governed import slope_change_scenario
from paths import CONFIG


def run(name, policy, margin="apriori", **options):
    sc = load_scenario(CONFIG / name)
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    x0, xh0, _ = sc.initial_state()
    opts = dataclasses.replace(sc.simulation, **options)
    return simulate(relation, sc.controller, Initial(x0, xh0), opts, policy,
                    governor=GovernorOptions(policy, margin)), (problem, cert, rmax)


def holds(s):
    return (s["output_error_within_epsilon"] and s["V_within_epsilon"] and s["jumps_apriori_failed"] == 0
            and s["jumps_measured_failed"] == 0 and s["rbar_violations"] == 0 and s["input_within_bound"])


@pytest.mark.slow
def test_aggressive_gain_breaks_the_corollary_without_the_governor_and_not_with_it():
    off, _ = run("aggressive_gain.yaml", "off")
    assert off.summary()["jumps_apriori_failed"] == 3            # k̂ × 10: every jump beyond its allowance
    for policy in ("clip", "spread"):
        res, _ = run("aggressive_gain.yaml", policy)
        s = res.summary()
        assert holds(s), (policy, s)
        assert s["jumps_limited"] == 3
    spread, _ = run("aggressive_gain.yaml", "spread")
    clip, _ = run("aggressive_gain.yaml", "clip")
    assert spread.summary()["withheld_at_end"] == 0 < clip.summary()["withheld_at_end"]
    # spread reaches the controller's intent: û = −k̂ x̂ again once everything is released
    k_final = 0.04
    assert spread.uhat[-1, 0] == pytest.approx(-k_final * spread.xhat[-1, 0], rel=1e-12)


@pytest.mark.parametrize("margin", ["apriori", "measured"])
def test_step_commands_break_epsilon_without_the_governor_and_keep_it_with_spread(margin):
    off, _ = run("step_commands.yaml", "off")
    assert off.summary()["max_output_error"] > 0.5 and off.summary()["jumps_apriori_failed"] == 2
    res, (problem, cert, rmax) = run("step_commands.yaml", "spread", margin)
    s = res.summary()
    assert holds(s), s
    rate_bound = cf.rate_bound(cf.rbar1(problem, cert), cf.rbar2(problem, cert), cf.rbar3(cert), rmax,
                               problem.xhat_max, problem.uhat_max)
    assert s["max_rate"] <= rate_bound * (1 + 1e-12)             # the ramps respect Thm 4.2 (i)
    assert s["withheld_at_end"] == 0 and abs(res.uhat[-1, 0]) < 1e-12   # the intent (0 after t = 20) is reached


def test_the_measured_margin_is_never_looser_than_the_apriori_one():
    """The room is ε minus the larger of ω and the bound from the measurements (core/governor.py): every
    allowance the measured governor used is within the a-priori one the interface checks the same jump with."""
    apriori, _ = run("step_commands.yaml", "spread", "apriori")
    measured, _ = run("step_commands.yaml", "spread", "measured")
    assert holds(measured.summary()) and holds(apriori.summary())
    checks = {round(j.t, 9): j for j in measured.jumps}
    limits = [lim for lim in measured.limits if lim.kind == "jump"]
    assert limits and all(lim.allowance <= checks[round(lim.t, 9)].allowance + 1e-12 for lim in limits
                          if round(lim.t, 9) in checks)


def test_a_governor_with_nothing_to_limit_changes_nothing():
    off, _ = run("case_study_1.yaml", "off", mode="sampled", duration=200.0)
    spread, _ = run("case_study_1.yaml", "spread", mode="sampled", duration=200.0)
    assert spread.summary()["jumps_limited"] == 0
    for key in ("x", "xhat", "uhat", "u", "V"):
        np.testing.assert_array_equal(getattr(spread, key), getattr(off, key))


def test_continuous_and_sampled_modes_govern_the_same_abstract_trajectory():
    cont, _ = run("aggressive_gain.yaml", "spread", mode="continuous", output_step=0.1)
    samp, _ = run("aggressive_gain.yaml", "spread", mode="sampled")
    assert cont.summary()["releases"] == samp.summary()["releases"]
    grid = np.isin(np.round(cont.t, 9), np.round(samp.t, 9))
    np.testing.assert_allclose(cont.xhat[grid][-5:], samp.xhat[-5:], rtol=1e-9)


def test_the_governor_admits_no_burst_of_jumps(paper_problem, paper_cert):
    """docs/several_jumps.md: 30 jumps of 0.0482 1 ms apart break ε ungoverned; governed, every one passes."""
    knots = [(0.0, [0.0])]
    for i in range(30):
        t = 1.0 + 0.001 * i
        knots += [(t, [-0.0482 * i]), (t, [-0.0482 * (i + 1)])]
    ctl = Profile(1, 1, knots)
    init = Initial(np.array([0.0, -0.1946]), np.zeros(1))
    opts = SimOptions(duration=3.0, mode="sampled", step=0.001)
    off = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, init, opts)
    gov = simulate(Relation(paper_problem, paper_cert, 0.1), ctl, init, opts, governor=GovernorOptions("spread"))
    assert off.summary()["max_V"] > 0.5
    assert holds(gov.summary()) and gov.summary()["jumps_limited"] >= 29


def test_the_scenario_key_governor():
    base = yaml.safe_load((CONFIG / "aggressive_gain.yaml").read_text())
    assert parse_scenario({**base, "governor": False}).governor.policy == "off"      # YAML `governor: off`
    assert parse_scenario({**base, "governor": {"policy": "clip", "margin": "measured"}}).governor == \
        GovernorOptions("clip", "measured")
    assert parse_scenario({k: v for k, v in base.items() if k != "governor"}).governor == GovernorOptions()
    for bad, where in (("fast", "governor"), ({"policy": "spread", "speed": 1}, "governor.speed"),
                       ({"margin": "guess"}, "governor.margin")):
        with pytest.raises(InputError, match=f"^{where}"):
            parse_scenario({**base, "governor": bad})
    sc = parse_scenario({**base, "governor": {"margin": "measured"}})
    relation = sc.resolve().relation
    with pytest.raises(InputError, match="governor.margin: 'measured' needs simulation.mode 'sampled'"):
        simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), SimOptions(mode="continuous"),
                 governor=sc.governor)


@pytest.mark.parametrize("h", [0.1, 0.2, 0.5])
def test_auto_fraction_keeps_epsilon_between_samples(h):
    """`auto` takes the largest jump fraction the sampled-data certificate admits at h: the governed ZOH loop
    keeps V_g ≤ ε at and between samples, and every jump it makes is in the certificate's class."""
    from test_sampled import dense_run, in_sampled_class
    from gaas_ros.core.sampled import sampled_certificate

    sc = load_scenario(CONFIG / "step_commands.yaml")
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    x0, xh0, uh0 = sc.initial_state()
    v0 = cf.simulation_function(cert, x0, xh0, uh0)
    gov = GovernorOptions("spread", "apriori", "auto")
    s, V, err = dense_run(problem, cert, sc.controller, x0, xh0, h, 60.0, rmax, governor=gov)
    f = s.governor["jump_fraction"]
    best = sampled_certificate(relation, h, v0).jump_fraction_certified
    if best >= 0:
        assert f == pytest.approx(min(best, 1.0)) and sampled_certificate(relation, h, v0, f).holds
        assert V.max() <= 0.5 and err.max() <= 0.5
        assert in_sampled_class(cert, problem.epsilon, rmax, v0, s.jumps, f)
    else:                              # h is beyond every certified step: the Corollary's f = 1, and a note
        assert f == 1.0 and "admits no jumps" in s.governor["jump_fraction_note"]
    assert s.summary()["jumps_limited"] == 2 and s.summary()["jumps_apriori_failed"] == 0


def undeclared(res, rate_bound, h):
    """The interface's test: a change of û between samples that no announced jump and no admissible rate explain."""
    out = []
    for k in range(1, res.t.size):
        inside = sum((np.array(j.delta) for j in res.jumps if res.t[k - 1] < j.t <= res.t[k]), np.zeros(1))
        if np.linalg.norm(res.uhat[k] - res.uhat[k - 1] - inside) > rate_bound * h:
            out.append(res.t[k])
    return out


@pytest.mark.parametrize("slope", [-0.04, -0.1])
def test_the_rate_bound_holds_through_mode_changes_and_fast_ramps(tmp_path, slope):
    sc = load_scenario(slope_change_scenario(tmp_path, slope))
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    rate_bound = cf.rate_bound(cf.rbar1(problem, cert), cf.rbar2(problem, cert), cf.rbar3(cert), rmax,
                               problem.xhat_max, problem.uhat_max)
    res = simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), sc.simulation,
                   governor=sc.governor)
    s = res.summary()
    assert s["max_rate"] <= rate_bound and s["rbar_violations"] == 0 and s["jumps_apriori_failed"] == 0
    assert not undeclared(res, rate_bound, 0.1)
    # a ramp faster than the bound (0.1 > 0.0486) is held back, reported once, and caught up with afterwards
    assert s["rates_limited"] == (1 if -slope > rate_bound else 0)
    assert s["withheld_at_end"] == 0 and res.uhat[-1, 0] == pytest.approx(-1.0 + slope * 10, abs=1e-9)
