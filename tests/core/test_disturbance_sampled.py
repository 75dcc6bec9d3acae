"""A declared disturbance in the sampled-data certificate and the governor (docs/sampled_data.md (S15),
docs/robustness.md (R3)): w̄ = 0 changes no figure, w̄ > 0 takes the abstract signals' rate (not the step),
and one zero-order-hold step driven by the worst disturbances stays within the step's bound."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.linalg import expm, sqrtm

from gaas_ros.core import certificate as cf
from gaas_ros.core.disturbance import residual_gain
from gaas_ros.core.governor import Governor, GovernorOptions, governable_step
from gaas_ros.core.relation import Relation
from gaas_ros.core.sampled import max_step, sampled_certificate, step_bounds
from gaas_ros.core.scenario import parse_scenario

CASE1 = yaml.safe_load((Path(__file__).parents[2] / "gaas_ros/config/case_study_1.yaml").read_text())
W = 0.02                 # w̄ (E = I): r̄_w w̄ = 0.046 of r̄max = 0.1
H = 0.1                  # the scenario's step


def case1(disturbance: dict | None):
    """(problem, cert, r̄max, V_g(t0)) of case study 1 with `disturbance` added to its yaml dict."""
    data = copy.deepcopy(CASE1)
    if disturbance is not None:
        data["disturbance"] = disturbance
    sc = parse_scenario(data, "case_study_1.yaml")
    relation = sc.resolve().relation
    problem, cert, rmax = relation.problem, relation.cert, relation.rbar_max
    return problem, cert, rmax, float(cf.simulation_function(cert, *sc.initial_state()))


def governor(problem, cert, rmax, v0, **options):
    return Governor(Relation(problem, cert, rmax), H, GovernorOptions(**options), 0.0, v0)


def test_a_zero_bound_changes_no_sampled_or_governor_figure():
    plain, zero = case1(None), case1({"bound": 0.0})
    for h in (H, 0.1523, 0.5):
        assert (sampled_certificate(Relation(*zero[:3]), h, zero[3]).to_dict()
                == sampled_certificate(Relation(*plain[:3]), h, plain[3]).to_dict())
        assert step_bounds(Relation(*zero[:3]), h) == step_bounds(Relation(*plain[:3]), h)
    assert max_step(Relation(*zero[:3]), zero[3]).to_dict() == max_step(Relation(*plain[:3]), plain[3]).to_dict()
    gz, gp = governor(*zero), governor(*plain)
    assert (gz.rate_bound, gz.fraction, gz.note) == (gp.rate_bound, gp.fraction, gp.note)


def test_the_disturbance_takes_the_signals_rate_and_not_the_step():
    p0, cert, rmax, v0 = case1(None)
    pw = case1({"bound": W})[0]
    rw, r3 = cf.rbar_w(pw, cert), cf.rbar3(cert)
    s0, sw = sampled_certificate(Relation(p0, cert, rmax), H, v0), sampled_certificate(Relation(pw, cert, rmax), H, v0)
    # case study 1: r̄1 = r̄2 = 0, so the rate is what r̄_w w̄ leaves of r̄max, over r̄3 (R3)
    assert sw.rate_bound == pytest.approx((rmax - rw * W) / r3, rel=1e-12)
    assert sw.rate_bound < s0.rate_bound
    # Q = R = 0: c = (r̄max − r̄_w w̄) ∫‖e^{Aτ}‖_M + w̄ β(h) (S15), with the β(h) of the residual test (R5)
    integral = s0.intersample_drift / rmax
    beta = (sw.intersample_drift - (rmax - rw * W) * integral) / W
    assert beta == pytest.approx(residual_gain(cert.M, pw.concrete.A, np.eye(2), H), rel=1e-9)
    assert beta <= rw * integral * (1 + 1e-12)       # ‖M^½e^{Aτ}E‖ ≤ ‖e^{Aτ}‖_M r̄_w: c does not grow
    for h in (1e-3, 0.05, H, 0.1523, 0.3):
        assert step_bounds(Relation(pw, cert, rmax), h).c <= step_bounds(Relation(p0, cert, rmax), h).c * (1 + 1e-12)
    # h → 0: c(h)/h → r̄max with or without w (the shares add up to r̄max, as in (R3))
    assert step_bounds(Relation(pw, cert, rmax), 1e-5).c / 1e-5 == pytest.approx(rmax, rel=1e-4)
    # so h* does not shrink: case study 1 at f = 0.5, 0.15226 s without, 0.15244 s with w̄ = 0.02
    h0, hw = max_step(Relation(p0, cert, rmax), v0).h_star, max_step(Relation(pw, cert, rmax), v0).h_star
    assert h0 == pytest.approx(0.15226, abs=1e-4) and hw == pytest.approx(0.15244, abs=1e-4)
    assert hw >= h0 * (1 - 1e-3)
    # ω, and the jump room, keep r̄max: the worst bound's limit is unchanged up to the c it saves
    assert sw.continuous_drift_level == s0.continuous_drift_level


@pytest.mark.parametrize("w", [0.005, 0.01, 0.02, 0.04])
def test_the_governors_rate_shrinks_with_w_and_its_jump_room_stays(w):
    p0, cert, rmax, v0 = case1(None)
    pw = case1({"bound": w})[0]
    g0, gw = governor(p0, cert, rmax, v0), governor(pw, cert, rmax, v0)
    assert gw.rate_bound == pytest.approx(Relation(pw, cert, rmax).budget / cf.rbar3(cert), rel=1e-12)
    assert gw.rate_bound < g0.rate_bound
    # the a-priori room ε − ω(τ⁻) is that of r̄max (R3); `auto` takes f* at h, which the tighter c can only raise
    for t in (0.0, 1.0, 30.0, 1e3):
        assert gw.monitor.omega(t) == g0.monitor.omega(t)
    assert g0.fraction <= gw.fraction <= 1.0
    # the measured margin's step bounds: the same ρ, G, J, and c no larger
    h0, hw = governable_step(Relation(p0, cert, rmax), H), governable_step(Relation(pw, cert, rmax), H)
    assert (hw.rho, hw.G, hw.J) == (h0.rho, h0.G, h0.J) and hw.c <= h0.c


def test_a_disturbance_beyond_the_budget_is_refused_with_its_share():
    p0, cert, rmax, v0 = case1(None)
    over = case1({"bound": 1.01 * rmax / cf.weighted_norm(cert.M, np.eye(2))})[0]   # past w̄max(0) (R4)
    s = sampled_certificate(Relation(over, cert, rmax), H, v0)
    assert not s.holds and s.rate_bound == -np.inf
    assert any("r̄_w w̄" in n for n in s.notes)
    b = step_bounds(Relation(over, cert, rmax), H)
    assert b.c == np.inf and "r̄_w w̄" in (b.governable(over.epsilon) or "")
    g = governor(over, cert, rmax, v0)
    assert g.rate_bound == -np.inf and g.fraction == 1.0 and "admits no jumps" in g.note   # `gaas verify` refuses it


def _step_maps(A, B, E, dt):
    """e^{A dt}, ∫_0^dt e^{Aσ}dσ B, ∫_0^dt e^{Aσ}dσ E, exactly (one expm of the augmented matrix)."""
    n, m, k = A.shape[0], B.shape[1], E.shape[1]
    Z = np.zeros((n + m + k, n + m + k))
    Z[:n, :n], Z[:n, n:n + m], Z[:n, n + m:] = A, B, E
    X = expm(Z * dt)
    return X[:n, :n], X[:n, n:n + m], X[:n, n + m:]


@pytest.mark.parametrize("E", [np.eye(2), np.array([[0.0], [1.0]])], ids=["E=I", "E=B"])
def test_one_held_step_with_the_worst_disturbance_stays_within_the_step_bound(E):
    """From states on the level set V_g = V (x̂ = 0, û = 0 held, so the abstract signals do not act) one ZOH
    step at h = 0.15 under disturbances with ‖w‖ = w̄: greedy (w̄ EᵀMe/‖EᵀMe‖, the largest dV_g/dt), aligned
    with the end-of-step direction (the w that maximises ⟨v, M^½ e(h)⟩), and constant ones. V_g on a grid of
    256 substeps stays below G V + w̄ β(h) ≤ G V + c(h) inside the step and ρ V + w̄ β(h) at its end."""
    problem, cert, rmax, _ = case1({"bound": 0.0})
    rw = cf.weighted_norm(cert.M, E)
    w_bar = 0.9 * rmax / rw                                  # 90 % of w̄max(0): the signals keep 10 % of r̄max
    problem, cert, rmax, _ = case1({"bound": float(w_bar), "E": E.tolist()})
    A, B, K, M = problem.concrete.A, problem.concrete.B, cert.K, cert.M
    h, N, V = 0.15, 256, 0.45
    dt = h / N
    sb = step_bounds(Relation(problem, cert, rmax), h)
    beta = residual_gain(M, A, E, h)
    Mh = np.real(sqrtm(M))
    Pd, Gd, Ed = _step_maps(A, B, E, dt)
    Psi_h = expm(A * h) + _step_maps(A, B, E, h)[1] @ K
    norm = lambda e: float(np.sqrt(e @ M @ e))  # noqa: E731
    unit = lambda v: v / np.linalg.norm(v) if np.linalg.norm(v) > 0 else 0 * v  # noqa: E731
    back = [E.T @ expm(A.T * (h - (j + 0.5) * dt)) @ Mh for j in range(N)]     # Eᵀ Φ(h − σ)ᵀ M^½ at midpoints
    worst_gap, worst_end = -np.inf, -np.inf
    for theta in np.linspace(0, 2 * np.pi, 24, endpoint=False):
        e0 = np.linalg.solve(Mh, V * np.array([np.cos(theta), np.sin(theta)]))
        assert norm(e0) == pytest.approx(V, rel=1e-12)
        u = K @ e0                                           # u_k = K e_k + Q x̂_k + R û_k, x̂ = û = 0
        v = unit(Mh @ Psi_h @ e0)
        aligned = [w_bar * unit(b @ v) for b in back]
        adversaries = {"greedy": None, "aligned": aligned}
        for i in range(E.shape[1]):
            for sign in (1.0, -1.0):
                adversaries[f"constant {sign:+g} e{i}"] = [sign * w_bar * np.eye(E.shape[1])[i]] * N
        for name, ws in adversaries.items():
            e, Vs = e0.copy(), []
            for j in range(N):
                w = w_bar * unit(E.T @ M @ e) if ws is None else ws[j]
                assert np.linalg.norm(w) <= w_bar * (1 + 1e-12)
                e = Pd @ e + Gd @ u + Ed @ w
                Vs.append(norm(e))
            assert max(Vs) <= sb.G * V + w_bar * beta, name
            assert max(Vs) <= sb.G * V + sb.c, name
            assert Vs[-1] <= sb.rho * V + w_bar * beta, name
            worst_gap = max(worst_gap, Vs[-1] - norm(Psi_h @ e0))
            worst_end = max(worst_end, Vs[-1])
    # the disturbance term is nearly attained: the aligned w adds ≥ 90 % of w̄ β(h) in the worst direction
    assert worst_gap >= 0.9 * w_bar * beta
    assert worst_end <= sb.rho * V + w_bar * beta
