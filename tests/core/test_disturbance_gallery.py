"""Runs under a declared disturbance x' = A x + B u + E w, ‖w‖ ≤ w̄ (docs/robustness.md) on two gallery
systems (config/examples, docs/gallery.md), as tests/core/test_disturbance_runs.py does for case study 1.

Systems, each with w entering where the input does (a matched force / jerk):

* triple integrator, E = [0 0 1]ᵀ (w adds to the jerk u);
* Hill frame, E = [0; I] (w adds to the thrust on both axes).

Two-mass is not used: with its controller the governor releases the part of the t = 7 s jump it withholds in
ramps at the full rate bound, so the run's sup ‖dû/dt‖ is the rate bound (0.774) and w̄max at that rate is 0
(5e-10): no room for any w̄.

w̄ (item 1): ρ is the largest ‖dû/dt‖ the scenario's run actually has without a disturbance, the summary's
`max_rate` (the larger of the continuous and the sampled run; the sampled one is a sup over each step), and
w̄ = 0.999 · verify(..., rate=ρ).bounds.w_bar_max_at_rate = 0.999 (r̄max − r̄3 ρ) / r̄_w (r̄1 = r̄2 = 0 on both).
core/governor.intent_rate_bound cannot be used for the triple integrator (û = −k̂ x̂ needs xhat_max, not
declared: it gives ∞); the measured ρ is checked against the analytic one instead: triple integrator
sup k̂² x̂ = 0.12² · 5 = 0.072 (x̂ falls from 5), Hill frame the turn ramp ‖(−0.4, 0.4)‖ / 1 s = 0.4√2.
The governor limits nothing in these runs (no ramps of its own eat the rate budget).

Durations are cut to what covers both scenario jumps (triple integrator: x̂ = 2.5 at t ≈ 5.8 s, x̂ = 1 at
t ≈ 11.9 s; Hill frame: t = 1 s, 9 s), to keep the file fast."""

import dataclasses

import numpy as np
import pytest
import yaml

from gaas_ros.core import certificate as cf
from gaas_ros.core.governor import GovernorOptions, jump_fraction
from gaas_ros.core.sampled import max_step, sampled_certificate
from gaas_ros.core.scenario import parse_scenario
from gaas_ros.core.simulation import Initial, simulate
from gaas_ros.core.verification import verify

from paths import CONFIG

SYSTEMS = {   # name: (E, run duration, analytic sup ‖dû/dt‖ of the scenario's controller)
    "triple_integrator": ([[0.0], [0.0], [1.0]], 15.0, 0.12 ** 2 * 5.0),
    "hill_frame": ([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 10.0, 0.4 * np.sqrt(2.0)),
}
KINDS = ("random", "sinusoid", "worst_case")
SCALE = 0.999
NEGATIVE_SCALE = 20.0


def data_of(name: str, disturbance: dict | None = None) -> dict:
    data = yaml.safe_load((CONFIG / "examples" / f"{name}.yaml").read_text())
    if disturbance is not None:
        data["disturbance"] = disturbance
    return data


def run(data: dict, mode: str, duration: float, governor: GovernorOptions | None = None):
    sc = parse_scenario(data, data["name"])
    relation = sc.resolve().relation
    opts = dataclasses.replace(sc.simulation, mode=mode, duration=duration)
    return simulate(relation, sc.controller, Initial(*sc.initial_state()[:2]), opts,
                    governor=sc.governor if governor is None else governor, signal=sc.disturbance_signal)


@pytest.fixture(scope="module", params=sorted(SYSTEMS))
def system(request) -> dict:
    """The system's ρ (measured without a disturbance) and w̄ = 0.999 w̄max(ρ)."""
    name = request.param
    E, duration, analytic = SYSTEMS[name]
    plain = [run(data_of(name), mode, duration) for mode in ("continuous", "sampled")]
    for res in plain:
        assert res.limits == [] and res.summary()["jumps"] == 2
    rho = max(res.summary()["max_rate"] for res in plain)
    assert rho == pytest.approx(analytic, rel=1e-6)
    sc = parse_scenario(data_of(name, {"E": E, "bound": 0.0}), name)
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    b = verify(problem, cert, rbar_max=rmax, rate=rho).bounds
    assert b.rbar1 == b.rbar2 == 0
    assert b.w_bar_max_at_rate == pytest.approx((rmax - b.rbar3 * rho) / b.rbar_w, rel=1e-12)
    assert 0 < b.w_bar_max_at_rate < b.w_bar_max_held
    return {"name": name, "E": E, "duration": duration, "rho": rho, "w_bar": 0.999 * b.w_bar_max_at_rate}


def signal(kind: str, w_bar: float, n_w: int, step: float, scale: float = SCALE) -> dict:
    if kind == "random":
        return {"type": "random", "period": 3 * step, "seed": 5, "scale": scale}
    if kind == "sinusoid":    # ‖amplitude‖ = w̄
        return {"type": "sinusoid", "frequency": 0.3, "amplitude": [w_bar / np.sqrt(n_w)] * n_w, "scale": scale}
    return {"type": kind, "scale": scale}


def test_the_step_is_certified_under_w_bar(system):
    """The scenario's step h is within the sampled-data certificate with w̄ declared, for the jump fraction f the
    run takes (the governor's `auto`: the largest f certified at h), and h ≤ h* of max_step for the fraction
    `auto` has to certify (GovernorOptions.fraction_to_certify, 0). (h* at the run's own f is h itself, to the
    bisection's tolerance, since `auto` picks the largest f that h certifies: not a margin.)"""
    data = data_of(system["name"], {"E": system["E"], "bound": system["w_bar"]})
    sc = parse_scenario(data, system["name"])
    relation = sc.resolve().relation
    cert = relation.cert
    v0 = cf.simulation_function(cert, *sc.initial_state())
    h = sc.simulation.step
    f = jump_fraction(relation, h, sc.governor, v0)[0]
    assert 0 < f <= 1
    at = sampled_certificate(relation, h, v0, f)
    assert at.holds and at.rate_bound >= system["rho"]
    assert sc.governor.fraction_to_certify() == 0.0
    m = max_step(relation, v0, sc.governor.fraction_to_certify(), tol=1e-2, scan=16)
    assert m.h_star is not None and h <= m.h_star


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
@pytest.mark.parametrize("kind", KINDS)
def test_within_w_bar_keeps_epsilon(system, kind, mode):
    """(2) Each signal at 0.999 w̄ (w̄ itself 0.999 w̄max(ρ)): V_g ≤ ε, ‖y − ŷ‖ ≤ ε, no step beyond the
    residual bound, verdict 'within ε', and (3) both of the scenario's jumps pass under the disturbance."""
    name, w_bar = system["name"], system["w_bar"]
    step = data_of(name)["simulation"]["step"]
    data = data_of(name, {"E": system["E"], "bound": w_bar,
                          "signal": signal(kind, w_bar, len(system["E"][0]), step)})
    res = run(data, mode, system["duration"])
    s = res.summary()
    assert s["max_V"] <= s["epsilon"] and s["max_output_error"] <= s["epsilon"]
    assert s["mismatch_steps"] == 0 and s["mismatch_first_t"] is None and s["verdict"] == "within ε"
    assert s["rbar_violations"] == 0 and s["max_rbar"] <= s["signal_budget"] < s["rbar_max"]
    assert s["jumps"] == 2 and s["jumps_apriori_failed"] == 0 and s["jumps_measured_failed"] == 0
    assert s["max_rate"] <= system["rho"] * (1 + 1e-9) and res.limits == []
    assert s["max_mismatch"] <= SCALE * w_bar * (1 + 1e-9)


def test_designed_jump_at_99_percent_of_the_room_under_worst_case():
    """(3) Hill frame, continuous mode, governor off (it would take only its sampled-data fraction f < 1 of the
    jump; the monitor judges continuous runs at the Corollary's f = 1): û ramps at exactly ρ = 0.4√2 for
    0.35 s, jumps at τ = 1 s by δ with ‖M^{1/2}Sδ‖ = 0.99 (ε − ω(τ⁻)) (Bounds.admissible_jump), and ramps back
    to 0 at ρ; w is worst_case at 0.999 w̄. The rate and w̄ use the whole budget r̄max (to 0.1 %), the jump
    99 % of the jump room: V_g ≤ ε must still hold."""
    name = "hill_frame"
    E, _, rho = SYSTEMS[name]
    sc0 = parse_scenario(data_of(name, {"E": E, "bound": 0.0}), name)
    relation = sc0.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    b = verify(problem, cert, rbar_max=rmax, rate=rho, initial=sc0.initial_state()).bounds
    w_bar = 0.999 * b.w_bar_max_at_rate
    tau, t_ramp = 1.0, 0.35
    assert b.initial_value < 1e-12                       # e(0) = 0 to rounding
    room = b.admissible_jump(tau, 0.0, problem.epsilon, cert.a1)
    w, V = np.linalg.eigh(cert.M)
    Mh = (V * np.sqrt(w)) @ V.T
    d = np.array([-1.0, 0.0])                                # δ along −x: x̂ moves toward the target
    delta = d * 0.99 * room / np.linalg.norm(Mh @ cert.S @ d)
    u_before = np.array([0.0, -rho * t_ramp])
    u_after = u_before + delta
    t_back = np.linalg.norm(u_after) / rho
    assert np.linalg.norm(u_after) <= problem.uhat_max
    knots = [{"t": 0.0, "u": [0.0, 0.0]}, {"t": tau - t_ramp, "u": [0.0, 0.0]},
             {"t": tau, "u": u_before.tolist()}, {"t": tau, "u": u_after.tolist()},
             {"t": tau + t_back, "u": [0.0, 0.0]}]
    data = data_of(name, {"E": E, "bound": w_bar, "signal": {"type": "worst_case", "scale": SCALE}})
    data["controller"] = {"type": "profile", "knots": knots}
    res = run(data, "continuous", 4.0, governor=GovernorOptions("off"))
    s = res.summary()
    assert np.linalg.norm(Mh @ cert.S @ delta) == pytest.approx(0.99 * room, rel=1e-12)
    assert s["max_rate"] == pytest.approx(rho, rel=1e-9)
    assert s["jumps"] == 1 and s["jumps_apriori_failed"] == 0 and s["jumps_measured_failed"] == 0
    assert s["max_V"] <= s["epsilon"] and s["max_output_error"] <= s["epsilon"]
    assert s["mismatch_steps"] == 0 and s["verdict"] == "within ε" and s["rbar_violations"] == 0


@pytest.mark.parametrize("mode", ["continuous", "sampled"])
def test_worst_case_far_beyond_w_bar_is_flagged_before_epsilon_breaks(system, mode):
    """(4) Negative control: worst_case at 20 w̄ drives V_g past ε, and the residual test flags ‖w‖ > w̄ no
    later than the first sample with V_g > ε."""
    data = data_of(system["name"], {"E": system["E"], "bound": system["w_bar"],
                                    "signal": {"type": "worst_case", "scale": NEGATIVE_SCALE}})
    res = run(data, mode, 2.0)
    s = res.summary()
    over = np.nonzero(res.V > s["epsilon"])[0]
    assert s["max_V"] > s["epsilon"] and over.size
    assert s["mismatch_first_t"] is not None and s["mismatch_first_t"] <= res.t[over[0]]
    assert s["mismatch_first_step"] <= over[0] and s["verdict"].startswith("guarantee void from t = ")
