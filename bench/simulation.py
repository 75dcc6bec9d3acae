"""Offline simulation against scipy solve_ivp (RK45, rtol 1e-9) on the same closed loop: sampled mode
(steps/s, accuracy) and continuous mode with events (time, event-location accuracy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from gaas_ros.core import certificate as cf
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.simulation import Initial, SimOptions, simulate

from .common import Row, timed

CONFIG = Path(__file__).resolve().parents[1] / "gaas_ros" / "config"


def bench(quick: bool) -> list[Row]:
    sc = load_scenario(CONFIG / "case_study_2.yaml")
    relation = sc.resolve().relation
    problem, cert = relation.problem, relation.cert
    x0, xh0, _ = sc.initial_state()
    T, h = (20.0, 0.001) if quick else (100.0, 0.001)
    ours, t_ours = timed(lambda: simulate(relation, sc.controller, Initial(x0, xh0),
                                          SimOptions(duration=T, mode="sampled", step=h)))
    # the same ZOH loop with solve_ivp on every hold interval
    A, B = problem.concrete.A, problem.concrete.B

    def ivp():
        x = x0.copy()
        xs = [x]
        for k in range(ours.t.size - 1):
            u = cf.interface_input(cert, x, ours.xhat[k], ours.uhat[k])
            x = solve_ivp(lambda t, z: A @ z + B @ u, (0, h), x, method="RK45", rtol=1e-9, atol=1e-12).y[:, -1]
            xs.append(x)
        return np.array(xs)

    xs, t_ivp = timed(ivp)
    # accuracy against an independent exact reference (tight DOP853 per interval)
    ref = [x0.copy()]
    for k in range(ours.t.size - 1):
        u = cf.interface_input(cert, ref[-1], ours.xhat[k], ours.uhat[k])
        ref.append(solve_ivp(lambda t, z: A @ z + B @ u, (0, h), ref[-1], method="DOP853", rtol=1e-13,
                             atol=1e-14).y[:, -1])
    ref = np.array(ref)
    steps = ours.t.size - 1
    err_ours, err_ivp = np.abs(ours.x - ref).max(), np.abs(xs - ref).max()
    return [Row(f"offline sampled mode, n = 2, {steps} steps (steps/s)",
                f"{steps / t_ours:,.0f} (max error {err_ours:.1e})",
                f"solve_ivp RK45 rtol 1e-9: {steps / t_ivp:,.0f} (max error {err_ivp:.1e})",
                f"{t_ivp / t_ours:.1f}×", "≥ 20× solve_ivp; ≥ 10⁶ steps/s"), continuous()]


def continuous() -> Row:
    """Case study 1 in continuous mode (exact between events, Brent event location) against solve_ivp
    RK45 (rtol 1e-9) with terminal events on the same switching surfaces; both against the closed form
    of the switching times (x̂' = −k̂ x̂ on each region)."""
    sc = load_scenario(CONFIG / "case_study_1.yaml")
    relation = sc.resolve().relation
    problem, cert = relation.problem, relation.cert
    x0, xh0, _ = sc.initial_state()
    ctl, T, out = sc.controller, sc.simulation.duration, sc.simulation.output_step
    ours, t_ours = timed(lambda: simulate(relation, ctl, Initial(x0, xh0),
                                          SimOptions(duration=T, output_step=out)))
    closed, level = [], float(xh0[0])          # thresholds crossed downwards from x̂(0), gain of each region
    for i in range(len(ctl.thresholds) - 1, -1, -1):
        k = float(ctl.gains[i + 1][0, 0])
        closed.append((closed[-1] if closed else 0.0) + np.log(level / ctl.thresholds[i]) / k)
        level = ctl.thresholds[i]
    c, n = problem.concrete, problem.concrete.n

    def ivp() -> tuple[list[float], np.ndarray]:
        t, z, times = 0.0, np.concatenate([x0, xh0]), []
        while t < T:
            key = ctl.region(t, z[n:])
            mode = ctl.mode(key, t)

            def rhs(_s, y, mode=mode):
                uh = mode.value(y[n:])
                return np.concatenate([c.A @ y[:n] + c.B @ cf.interface_input(cert, y[:n], y[n:], uh),
                                       problem.abstract.A @ y[n:] + problem.abstract.B @ uh])
            events = []
            for surf in ctl.surfaces(key):
                ev = lambda _s, y, surf=surf: y[n + surf.component] - surf.threshold  # noqa: E731
                ev.terminal = True
                events.append(ev)
            sol = solve_ivp(rhs, (t, T), z, method="RK45", rtol=1e-9, atol=1e-12, events=events or None)
            t, z = float(sol.t[-1]), sol.y[:, -1]
            if sol.status == 1:
                times.append(t)
                z[n:] -= 1e-12 * np.sign(z[n:])     # step off the surface into the next region
        return times, z

    (ivp_times, z_end), t_ivp = timed(ivp)
    ours_times = [j.t for j in ours.jumps]
    err = lambda times: max(abs(a - b) / b for a, b in zip(times, closed)) if len(times) == len(closed) \
        else float("nan")  # noqa: E731
    return Row(f"offline continuous mode with events, case study 1, {T:g} s, {len(closed)} switchings",
               f"{t_ours:.3f} s, switching times to {err(ours_times):.0e} relative",
               f"solve_ivp RK45 rtol 1e-9 with events: {t_ivp:.3f} s, to {err(ivp_times):.0e} relative",
               f"{t_ivp / t_ours:.1f}×", "- (exact event location)")
