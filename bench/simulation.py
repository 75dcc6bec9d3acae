"""Offline sampled mode against scipy solve_ivp (RK45, rtol 1e-9) on the same closed loop."""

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
    problem, cert, rmax, _ = sc.resolve()
    x0, xh0, _ = sc.initial_state()
    T, h = (20.0, 0.001) if quick else (100.0, 0.001)
    ours, t_ours = timed(lambda: simulate(problem, cert, sc.controller, Initial(x0, xh0),
                                          SimOptions(duration=T, mode="sampled", step=h), rmax))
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
    cont, t_cont = timed(lambda: simulate(problem, cert, sc.controller, Initial(x0, xh0),
                                          SimOptions(duration=T, output_step=h), rmax))
    return [Row(f"offline sampled mode, n = 2, {steps} steps (steps/s)",
                f"{steps / t_ours:,.0f} (max error {err_ours:.1e})",
                f"solve_ivp RK45 rtol 1e-9: {steps / t_ivp:,.0f} (max error {err_ivp:.1e})",
                f"{t_ivp / t_ours:.1f}×", "≥ 20× solve_ivp; ≥ 10⁶ steps/s"),
            Row(f"offline continuous mode with events, {cont.t.size} samples", f"{t_cont:.3f} s",
                f"sampled mode, same grid: {t_ours:.3f} s", f"{t_ours / t_cont:.1f}×", "-")]
