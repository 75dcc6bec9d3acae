"""The example gallery (config/examples): each spec re-synthesizes to a certificate at least as good as the
committed one, each committed scenario verifies, and its offline runs keep ε, b and every jump."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import yaml

from gaas_ros.core.relation import Relation
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.selection import select
from gaas_ros.core.simulation import Initial, simulate
from gaas_ros.core.synthesis import synthesize
from gaas_ros.core.verification import verify

from paths import CONFIG
from test_cli import gaas

GALLERY = CONFIG / "examples"
# name: number of jumps of the abstract controller's û (each must be admitted; the governor may split one
# into a limited jump and releases)
EXAMPLES = {"triple_integrator": 2, "two_mass": 2, "zero_at_zero": 0, "hill_frame": 2}
TOL = 0.02        # a re-run of the SDP may land 2 % off the committed optimum (solver, a1 search)


def _verified(name: str):
    sc = load_scenario(GALLERY / f"{name}.yaml")
    assert sc.certificate is not None, "the committed scenario must carry its certificate"
    return sc, verify(sc.problem, sc.certificate, rbar_max=sc.drift_budget(sc.certificate),
                      input_form=sc.input_form, initial=sc.initial_state())


@pytest.mark.parametrize("name", EXAMPLES)
@pytest.mark.slow
def test_synthesis_from_the_spec_is_at_least_as_good_as_the_committed_certificate(name):
    spec = load_scenario(GALLERY / f"{name}_synthesis.yaml")
    res = synthesize(spec.problem, spec.synthesis)
    assert res.verification.passed, res.verification.failures()
    sc, v = _verified(name)
    if spec.synthesis.objective == "max_rate":
        assert res.objective_value >= v.bounds.rate_bound * (1 - TOL)
        assert res.problem.epsilon == sc.problem.epsilon
    else:
        assert res.objective_value <= sc.problem.epsilon * (1 + TOL)
    # The committed file keeps the spec's budget split: the same room for jumps.
    assert v.bounds.jump_room == pytest.approx(res.verification.bounds.jump_room, rel=TOL, abs=1e-9)


@pytest.mark.slow
def test_synthesize_output_keeps_the_room_for_jumps(tmp_path):
    # `gaas synthesize -o` used to drop drift_fraction: the written scenario had the whole budget a1 ε / 2
    # for drift, so verify and the nodes rejected every jump the spec had left room for.
    out = tmp_path / "certified.yaml"
    r = gaas("synthesize", str(GALLERY / "triple_integrator_synthesis.yaml"), "--json", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "budget" in yaml.safe_load(out.read_text())
    v = gaas("verify", str(out), "--json")
    assert v.returncode == 0, v.stderr
    b = json.loads(v.stdout)["verification"]["bounds"]
    assert b["jump_room"] == pytest.approx(0.4 * 0.5, rel=1e-6)        # drift_fraction 0.6 of ε = 0.5
    assert b["jump_norm_allowance"] > 0.075                             # the example's largest jump


@pytest.mark.parametrize("name", EXAMPLES)
def test_committed_scenario_verifies_with_gaas_verify(name):
    r = gaas("verify", str(GALLERY / f"{name}.yaml"), "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["verification"]["passed"] is True


def test_what_each_certificate_is_made_of():
    _, tri = _verified("triple_integrator")
    assert tri.bounds.rbar1 == 0 and tri.bounds.rbar2 == 0
    sc, two = _verified("two_mass")
    assert two.bounds.rbar1 == 0 and two.bounds.rbar2 == 0 and not np.any(sc.certificate.Q)
    # S: mass 1 leads the load by the stretch m2/k that accelerates it; R = m1 + m2.
    np.testing.assert_allclose(sc.certificate.S.ravel(), [0.25, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(sc.certificate.R, [[2.0]], atol=1e-9)
    sc, hill = _verified("hill_frame")
    assert (sc.problem.concrete.m, sc.problem.abstract.m) == (2, 2) and hill.bounds.rbar2 == 0
    np.testing.assert_allclose(sc.certificate.Q, [[-3, 0], [0, 0]], atol=1e-9)       # cancels the tidal 3x
    np.testing.assert_allclose(sc.certificate.R, [[0, -2], [2, 0]], atol=1e-9)       # and the Coriolis terms
    sc, zero = _verified("zero_at_zero")
    sel = select(sc.problem)
    assert sel.invariant_zero_at_zero and not sel.sr_exact and zero.bounds.rbar2 > 0.5
    # û ≡ ‖û‖max = 1 is admissible and sends ŷ to 1, which a velocity against a spring cannot hold with
    # bounded force: no certificate has ε < 1. The tool's is within 10 % of that.
    assert 1.0 <= sc.problem.epsilon <= 1.1
    assert zero.bounds.rate_bound == pytest.approx(0.5, rel=1e-6) and zero.bounds.jump_room == pytest.approx(0)


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
@pytest.mark.parametrize("name", EXAMPLES)
def test_offline_runs_keep_epsilon_the_input_bound_and_every_jump(name, mode):
    sc, v = _verified(name)
    x0, xh0, _ = sc.initial_state()
    opts = dataclasses.replace(sc.simulation, mode=mode)
    res = simulate(Relation(sc.problem, sc.certificate, v.bounds.rbar_max), sc.controller,
                   Initial(x0, xh0, sc.initial.t0), opts, governor=sc.governor)
    s = res.summary()
    assert s["max_output_error"] <= s["max_V"] <= sc.problem.epsilon
    assert s["input_within_bound"] and s["saturated_samples"] == 0 and s["rbar_violations"] == 0
    assert s["jumps"] == EXAMPLES[name] + s["releases"] == s["jumps_apriori_passed"]
    assert s["jumps_measured_failed"] == 0
    assert s["max_rate"] <= v.bounds.rate_bound
    assert s["samples"] <= 1510           # a live run of it stays short
