"""Solver choice for every convex problem: Clarabel first, SCS as the fallback."""

from __future__ import annotations

import warnings

import cvxpy as cp

SOLVERS = ("CLARABEL", "SCS")
_OK = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


def solve_problem(prob: cp.Problem, solver: str | None = None) -> str:
    """Solve with `solver` (or Clarabel, then SCS); return 'SOLVER:status'. Never raises on solver failure."""
    order = (solver.upper(),) if solver else SOLVERS
    status = "not run"
    for name in order:
        if name not in cp.installed_solvers():
            status = f"{name}:not installed"
            continue
        try:
            kwargs = {"eps": 1e-9, "max_iters": 20000} if name == "SCS" else {}
            with warnings.catch_warnings():   # inaccurate solutions are caught by `verify`
                warnings.simplefilter("ignore", UserWarning)
                prob.solve(solver=name, **kwargs)
            status = f"{name}:{prob.status}"
        except cp.error.SolverError as exc:
            status = f"{name}:error ({exc})"
            continue
        if prob.status in _OK:
            return status
    return status


def solved(status: str) -> bool:
    return status.split(":", 1)[1] in _OK if ":" in status else False
