"""core/relation.py: one Relation carries r̄1–r̄3, the signals' budget, the drift level and the rate bound, computed
once, and the monitor, the governor, the sampled-data check and `verify` all judge with the same figures."""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from gaas_ros.core import certificate as cf
from gaas_ros.core.governor import Governor, GovernorOptions
from gaas_ros.core.monitor import Finding, Level, RelationMonitor
from gaas_ros.core.relation import Relation, Resolved
from gaas_ros.core.sampled import sampled_certificate, step_bounds
from gaas_ros.core.scenario import load_scenario, parse_scenario
from gaas_ros.core.verification import verify

from paths import CONFIG

E = [[0.0], [1.0]]


def disturbed() -> Relation:
    """Case study 1 with a declared disturbance: the budget r̄max − r̄_w w̄ differs from r̄max."""
    data = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    data["disturbance"] = {"E": E, "bound": 1e-4}
    return parse_scenario(data).resolve().relation


def test_the_figures_are_the_papers_formulas_and_the_same_as_verify_reports() -> None:
    rel = disturbed()
    p, c = rel.problem, rel.cert
    assert rel.rbars == (cf.rbar1(p, c), cf.rbar2(p, c), cf.rbar3(c))
    assert rel.budget == rel.rbar_max - cf.disturbance_drift(p, c) < rel.rbar_max
    assert rel.drift_level == 2.0 * rel.rbar_max / c.a1
    b = verify(p, c, rbar_max=rel.rbar_max).bounds
    assert (b.rbar1, b.rbar2, b.rbar3, b.drift_level, b.rate_bound) == (*rel.rbars, rel.drift_level, rel.rate_bound)
    assert rel.rbar(2.0, 3.0, 4.0) == cf.rbar(*rel.rbars, 2.0, 3.0, 4.0)


def test_the_monitor_governor_and_sampled_check_share_one_computation(monkeypatch: pytest.MonkeyPatch) -> None:
    rel = disturbed()
    calls = {"rbar1": 0, "disturbance_drift": 0}
    for name in calls:
        real = getattr(cf, name)

        def counted(*args, _real=real, _name=name):
            calls[_name] += 1
            return _real(*args)
        monkeypatch.setattr(cf, name, counted)
    v0 = 0.0
    mon = RelationMonitor(rel, 0.1)
    gov = Governor(rel, 0.1, GovernorOptions("spread"), 0.0, v0)
    at = sampled_certificate(rel, 0.1, v0)
    step_bounds(rel, 0.1)
    assert calls == {"rbar1": 1, "disturbance_drift": 1}                # once, however many use the relation
    assert mon.budget == rel.budget and gov.rate_bound == at.rate_bound == rel.rate_bound


def test_a_relation_is_frozen_and_takes_rbar_max_as_a_float(paper_problem, paper_cert) -> None:
    import numpy as np

    rel = Relation(paper_problem, paper_cert, np.float64(0.1))
    assert type(rel.rbar_max) is float and rel.rbar_max == 0.1
    with pytest.raises(dataclasses.FrozenInstanceError):
        rel.rbar_max = 0.2


def test_resolve_names_its_parts() -> None:
    sc = load_scenario(CONFIG / "case_study_1.yaml")
    resolved = sc.resolve()
    assert isinstance(resolved, Resolved) and resolved.synthesis is None
    assert resolved.problem is sc.problem and resolved.cert is sc.certificate and resolved.rbar_max == 0.1
    assert resolved.relation.rbar_max == sc.drift_budget(sc.certificate)


def test_findings_are_values_with_a_level(paper_problem, paper_cert) -> None:
    """A step beyond ε is an ERROR finding, saturation a WARN, each a frozen Finding with its text."""
    import numpy as np

    mon = RelationMonitor(Relation(paper_problem, paper_cert, 0.1), 0.1)
    r = mon.step(0.0, np.array([5.0, 0.0]), np.array([0.0]), np.array([0.0]), np.zeros(1), None, None)
    levels = {f.level for f in r.findings}
    assert levels == {Level.ERROR, Level.WARN}, r.findings
    error = next(f for f in r.findings if f.level is Level.ERROR)
    assert isinstance(error, Finding) and error.text.startswith("V_g = ") and "> ε = 0.5" in error.text
    with pytest.raises(dataclasses.FrozenInstanceError):
        error.text = ""
