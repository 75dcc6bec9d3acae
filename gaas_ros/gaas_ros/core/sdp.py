"""Solver choice for every convex problem: Clarabel first, SCS as the fallback."""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np

SOLVERS = ("CLARABEL", "SCS")
_OK = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
# Settings tried in turn until one reports a solution. Clarabel's default static regularisation (1e-8)
# perturbs the KKT system of the synthesis SDP, whose optima span W-eigenvalues from 1 to 1e6: it then
# stops "almost solved" well short of the optimum, by a different amount at each a1. At 1e-12 the same
# SDPs solve to "optimal"; the default is tried when 1e-12 does not reach "optimal" (near the flagship's
# peak, a1 ≥ 1.7 in the moderate box, 1e-12 fails where the default solves to "optimal").
# SCS (3.2): with its defaults (data normalisation, adaptive step scale) it stops, on the same SDPs, at
# iterates whose certificates scatter between neighbouring a1 from "no M ≻ 0" to a fraction of the
# optimum, so the a1 search sees noise. Without normalisation and with the scale fixed at 1 its iterates
# settle short of "optimal" but at every a1 alike: the verified rate rises with a1 to the cliff as
# Clarabel's does, so the a1 search can follow it. The defaults stay as the fallback when that reports
# no solution. The measurements: docs/synthesis_search.md.
SETTINGS = {"CLARABEL": ({"static_regularization_constant": 1e-12}, {}),
            "SCS": ({"eps": 1e-9, "max_iters": 20000, "normalize": False, "scale": 1.0, "adaptive_scale": False},
                    {"eps": 1e-9, "max_iters": 20000})}


def solve_problem(prob: cp.Problem, solver: str | None = None) -> str:
    """Solve with `solver` (or Clarabel, then SCS), each with its SETTINGS in turn until one reports `optimal`;
    when none does, the first `optimal_inaccurate` solution is restored and reported. Return 'SOLVER:status'.
    Never raises on solver failure."""
    order = (solver.upper(),) if solver else SOLVERS
    status = "not run"
    fallback: tuple[str, list] | None = None          # (status, variable values) of the first inaccurate solve
    for name in order:
        if name not in cp.installed_solvers():
            status = f"{name}:not installed"
            continue
        for kwargs in SETTINGS[name]:
            try:
                with warnings.catch_warnings():   # inaccurate solutions are caught by `verify`
                    warnings.simplefilter("ignore", UserWarning)
                    prob.solve(solver=name, warm_start=False, **kwargs)   # no reuse of a solver object and its settings
                status = f"{name}:{prob.status}"
            except cp.error.SolverError as exc:
                status = f"{name}:error ({exc})"
                continue
            if prob.status == cp.OPTIMAL:
                return status
            if prob.status in _OK and fallback is None:
                fallback = (status, [v.value for v in prob.variables()])
    if fallback is not None:
        for v, value in zip(prob.variables(), fallback[1]):
            v.value = value
        return fallback[0]
    return status


def value_of(x: cp.Expression) -> np.ndarray:
    """x's value after a solve that reported a solution (cvxpy types it Optional: None before one)."""
    v = x.value
    if v is None:
        raise RuntimeError(f"{x.name()} has no value: its problem reported no solution")
    return v


def solved(status: str) -> bool:
    return status.split(":", 1)[1] in _OK if ":" in status else False
