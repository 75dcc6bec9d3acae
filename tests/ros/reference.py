"""Shared by the live tests: the offline reference a live lockstep run must equal, `gaas launch` of a
recorded run, and the comparisons of a run's counts and trajectories with it."""

from __future__ import annotations

import math

import numpy as np

from gaas_ros.core.baseline import baseline_certificate, baseline_rbar_max
from gaas_ros.core.plants import make_plant
from gaas_ros.core.relation import Relation
from gaas_ros.core.scenario import load_scenario
from gaas_ros.core.simulation import Initial, SimOptions, simulate

from paths import CONFIG
from rosproc import gaas, unique_domain


def offline(path, step=None, duration=None, method="gaas", governor=None, saturate=False):
    """The offline sampled simulation a live lockstep run must equal: the scenario's step, duration and governor
    unless given, its disturbance signal and its plant (LTI, or MuJoCo: core/plants.make_plant)."""
    sc = load_scenario(path)
    relation = sc.resolve().relation
    if method == "baseline":
        problem, cert = relation.problem, baseline_certificate(relation.problem, relation.cert)
        relation = Relation(problem, cert, baseline_rbar_max(problem, cert))
    x0, xh0, _ = sc.initial_state()
    opts = SimOptions(duration=duration or sc.simulation.duration, mode="sampled", step=step or sc.simulation.step,
                      saturate=saturate)
    return simulate(relation, sc.controller, Initial(x0, xh0), opts, method,
                    governor=governor or sc.governor, signal=sc.disturbance_signal,
                    plant=make_plant(sc) if sc.plant.type != "lti" else None)


def launch(tmp_path, scenario, *extra):
    bag = tmp_path / "run.mcap"
    r = gaas(["launch", str(scenario), "--record", str(bag), "--quiet", *extra], unique_domain())
    return r, bag


SUMMARY_ROWS = {"steps": r"(?m)^\s+steps\s+(\d+)", "rbar_violations": r"r̄ > r̄max at steps\s+(\d+)",
                "saturated": r"saturated steps\s+(\d+)", "undeclared_jumps": r"undeclared jumps\s+(\d+)"}


def live_counts(stdout):
    """The interface's counters as `gaas launch` prints them in its summary."""
    import re

    out = {k: int(re.search(rx, stdout).group(1)) for k, rx in SUMMARY_ROWS.items()}
    m = re.search(r"jumps checked / passed / failed\s+(\d+) / (\d+) / (\d+) \(measured failures: (\d+)\)", stdout)
    out.update(jumps=int(m.group(1)), jumps_failed=int(m.group(3)), jumps_measured_failed=int(m.group(4)))
    return out


def assert_same_counts(stdout, off):
    """Live = offline counts: both come from core/monitor.RelationMonitor."""
    assert live_counts(stdout) == {k: off.monitor[k] for k in (*SUMMARY_ROWS, "jumps", "jumps_failed",
                                                                 "jumps_measured_failed")}, stdout


def assert_equal_trajectories(rec, off, tol=1e-9):
    assert rec["t"].size == off.t.size, "a step was lost"
    np.testing.assert_allclose(rec["t"], off.t, atol=1e-9)
    for key in ("x", "xhat", "uhat", "u"):
        np.testing.assert_allclose(rec[key], getattr(off, key), atol=tol, rtol=0, err_msg=key)
    np.testing.assert_allclose(rec["V"], off.V, atol=tol)
    np.testing.assert_allclose(rec["output_error"], off.output_error, atol=tol)


def jump_steps(duration, h=0.1):
    """The number of steps of case study 1 with jumps in [0, duration], from the offline simulation."""
    off = offline(CONFIG / "case_study_1.yaml", h, duration)
    return len({math.ceil(j.t / h - 1e-9) for j in off.jumps})
