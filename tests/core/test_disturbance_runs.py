"""Runs under a declared disturbance x' = A x + B u + E w, ‖w‖ ≤ w̄ (docs/robustness.md): `simulate` drives the
plant with the scenario's signal, and core/monitor.RelationMonitor tests every step against the residual
bound ‖M^{1/2} r_k‖ ≤ β(h) w̄ + noise term ((R5)) and judges r̄ against r̄max − r̄_w w̄ ((R3)).

Case study 1 with E = [0; 1] (w acts on the acceleration, like the input). w̄ is 0.999 of what the budget leaves
at the scenario's rate: (r̄max − r̄3 ρ) / r̄_w with ρ = 1.6e-4 (r̄1 = r̄2 = 0 here; ρ the largest ‖dû/dt‖ =
k̂² x̂ of the controller, 0.004² · 10 on x̂ < 10). 300 s covers the first jump (x̂ = 30 at t ≈ 290.18 s)."""

import dataclasses

import numpy as np
import pytest
import yaml

from gaas_ros.core import certificate as cf
from gaas_ros.core.monitor import Level, RelationMonitor, violations
from gaas_ros.core.scenario import parse_scenario
from gaas_ros.core.simulation import DISTURBANCE_KEYS, Initial, simulate
from gaas_ros.report import simulation_text

from paths import CONFIG

E = [[0.0], [1.0]]
RATE = 1.6e-4            # the controller's largest ‖dû/dt‖ = k̂² x̂ (û = −k̂ x̂, x̂' = û)
DURATION = 300.0
SIGNALS = {"random": {"type": "random", "period": 1.0, "seed": 3},
           "sinusoid": {"type": "sinusoid", "frequency": 0.05},      # amplitude: w̄ (set below)
           "worst_case": {"type": "worst_case"}}


def case_study(disturbance: dict | None):
    data = yaml.safe_load((CONFIG / "case_study_1.yaml").read_text())
    if disturbance is not None:
        data["disturbance"] = disturbance
    return parse_scenario(data)


@pytest.fixture(scope="module")
def w_bar() -> float:
    sc = case_study({"E": E, "bound": 0.0})
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    return 0.999 * (rmax - cf.rbar3(cert) * RATE) / cf.rbar_w(problem, cert)


def run(disturbance: dict | None, mode: str, duration: float = DURATION):
    sc = case_study(disturbance)
    relation = sc.resolve().relation
    opts = dataclasses.replace(sc.simulation, mode=mode, duration=duration)
    return simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), opts,
                    signal=sc.disturbance_signal)


def signal(kind: str, w_bar: float, scale: float) -> dict:
    s = dict(SIGNALS[kind], scale=scale)
    if kind == "sinusoid":
        s["amplitude"] = [w_bar]
    return s


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
@pytest.mark.parametrize("kind", sorted(SIGNALS))
def test_within_w_bar_keeps_epsilon(kind, mode, w_bar):
    """(a) Every signal at 0.999 w̄: V_g ≤ ε and ‖y − ŷ‖ ≤ ε, r̄ within r̄max − r̄_w w̄, no step beyond the
    residual bound, and the realized mismatch ≤ ‖w‖ (it under-estimates: it is the smallest consistent w̄)."""
    res = run({"E": E, "bound": w_bar, "signal": signal(kind, w_bar, 0.999)}, mode)
    s = res.summary()
    assert s["max_V"] <= s["epsilon"] and s["max_output_error"] <= s["epsilon"]
    assert s["rbar_violations"] == 0 and s["max_rbar"] <= s["signal_budget"] < s["rbar_max"]
    assert s["jumps"] == 1 and s["jumps_apriori_failed"] == 0 and s["jumps_measured_failed"] == 0
    assert s["mismatch_steps"] == 0 and s["mismatch_first_t"] is None and s["verdict"] == "within ε"
    assert 0.5 * w_bar < s["max_mismatch"] <= 0.999 * w_bar * (1 + 1e-9)
    assert res.assumption.shape[1] == 4 and np.all(res.assumption[:, 1] <= res.assumption[:, 2])
    assert not violations(s["epsilon"], s["max_V"], s["max_output_error"], s["jumps_apriori_failed"],
                          s["rbar_violations"], void_from=s["mismatch_first_t"])


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_worst_case_beyond_w_bar_is_flagged_first(mode, w_bar):
    """(b) worst_case beyond w̄: the residual test proves ‖w‖ > w̄ at the first step, before V_g leaves ε.
    Scale 3 keeps V_g ≤ ε on this system (the budget bound 2(r̄ + r̄_w w̄)/a1 is far from tight for this M): the
    guarantee is void all the same. Scale 10 drives V_g past ε (sample 6 in sampled mode)."""
    res = run({"E": E, "bound": w_bar, "signal": {"type": "worst_case", "scale": 3.0}}, mode, 30.0)
    s = res.summary()
    assert s["max_V"] <= s["epsilon"] and s["mismatch_first_step"] == 1
    assert s["verdict"].startswith("guarantee void from t = ")
    assert s["max_mismatch"] == pytest.approx(3 * w_bar, rel=1e-2)

    res = run({"E": E, "bound": w_bar, "signal": {"type": "worst_case", "scale": 10.0}}, mode, 30.0)
    s = res.summary()
    over = np.nonzero(res.V > s["epsilon"])[0]
    assert s["max_V"] > s["epsilon"] and over.size
    assert s["mismatch_first_t"] <= res.t[over[0]] and s["mismatch_first_step"] <= over[0]
    assert s["mismatch_steps"] == res.assumption.shape[0] == len(res.assumption)     # every step beyond
    why = violations(s["epsilon"], s["max_V"], s["max_output_error"], 0, 0, void_from=s["mismatch_first_t"])
    assert why[0].startswith(f"guarantee void from t = {s['mismatch_first_t']:.9g}")
    row = next(line for line in simulation_text([res]).splitlines() if line.startswith("mismatch beyond w̄ at steps"))
    assert row.endswith(f"  {s['mismatch_steps']} (first at t = {s['mismatch_first_t']:.6g})")


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_without_the_key_equals_bound_zero(mode):
    """(c) No `disturbance` key = bound 0 and no signal: the same run, bit for bit; only the summary's disturbance
    rows are added (and the test finds nothing beyond rounding)."""
    plain, zero = run(None, mode), run({"E": E, "bound": 0.0}, mode)
    for f in ("t", "x", "xhat", "uhat", "u", "V", "output_error", "rbar", "rate", "rate_sup"):
        assert np.array_equal(getattr(plain, f), getattr(zero, f)), f
    a, b = plain.summary(), zero.summary()
    assert not set(DISTURBANCE_KEYS) & set(a) and plain.assumption is None
    assert {k: v for k, v in b.items() if k not in DISTURBANCE_KEYS} == a
    assert b["mismatch_steps"] == 0 and b["verdict"] == "within ε"
    assert "mismatch beyond w̄" not in simulation_text([plain]) and "mismatch beyond w̄" in simulation_text([zero])


def test_monitor_step_value_for_a_node(w_bar):
    """The per-step value a node can publish: the last step's mismatch, whether it exceeded, and a diagnostic
    naming the step, ‖M^{1/2} r_k‖ and the bound; the first exceeded step is an ERROR finding."""
    sc = case_study({"E": E, "bound": w_bar})
    relation = sc.resolve().relation
    cert = relation.cert
    h = sc.simulation.step
    mon = RelationMonitor(relation, h, saturate=False)
    x0, xh, uh = sc.initial_state()
    rate = np.zeros(1)
    r0 = mon.step(0.0, x0, xh, uh, rate, None, [])
    assert mon.last_assumption() is None
    test = mon.residual_test(h)
    x1 = test.Phi @ x0 + test.Gamma @ r0.u
    mon.step(h, x1, xh, uh, rate, None, [])
    a = mon.last_assumption()
    assert a.step == 1 and not a.exceeded and a.mismatch == 0.0
    r = np.array([0.0, 2 * test.bound / np.sqrt(cert.M[1, 1])])             # ‖M^½ r‖ = 2 × the bound
    r2 = mon.step(2 * h, test.Phi @ x1 + test.Gamma @ mon.prev[2] + r, xh, uh, rate, None, [])
    a = mon.last_assumption()
    assert a.exceeded and a.step == 2 and a.residual == pytest.approx(2 * test.bound)
    assert "step 2" in a.text and f"{a.residual:.6g}" in a.text and f"{a.bound:.6g}" in a.text
    assert any(f.level is Level.ERROR and "void from t = 0.2" in f.text for f in r2.findings)
    assert mon.summary()["mismatch_steps"] == 1 and mon.void_from == pytest.approx(0.2)


def test_continuous_pieces_are_exact(w_bar):
    """Continuous mode with a constant w: the exact pieces (matrix exponential of the loop with [E; 0] w) equal
    a DOP853 integration of x' = A x + B u_g + E w (the saturated path, no sample clipped), and each piece's
    realized mismatch is at most ‖w‖."""
    dist = {"E": E, "bound": w_bar, "signal": {"type": "constant", "value": [0.999 * w_bar]}}
    exact = run(dist, "continuous", 30.0)
    sc = case_study(dist)
    relation = sc.resolve().relation
    opts = dataclasses.replace(sc.simulation, mode="continuous", duration=30.0, saturate=True)
    ode = simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), opts,
                   signal=sc.disturbance_signal)
    assert not ode.saturated.any() and np.array_equal(exact.t, ode.t)
    assert np.allclose(exact.x, ode.x, rtol=0, atol=1e-8)
    assert exact.assumption.shape[0] == exact.t.size - 1
    assert np.all(exact.assumption[:, 3] <= 0.999 * w_bar * (1 + 1e-9))
    assert np.all(exact.assumption[:, 3] >= 0.95 * w_bar)    # 0.98 ‖w‖: β(h) is an upper sum, w lies along E
