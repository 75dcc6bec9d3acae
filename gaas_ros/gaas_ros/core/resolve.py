"""Resolving a `synthesis:` scenario: the SDP synthesis, the one step of a scenario that needs cvxpy."""

from __future__ import annotations

from typing import Callable

from .relation import Relation, Resolved
from .synthesis import synthesize
from .synthesis_options import SynthesisOptions
from .systems import Problem


def synthesized(problem: Problem, options: SynthesisOptions, progress: Callable[[int, int, str], None] | None = None
                ) -> Resolved:
    """The synthesized relation (its problem with the certified ε, max_disturbance: and w̄) and the result."""
    result = synthesize(problem, options, progress)
    return Resolved(Relation(result.problem, result.certificate, result.verification.bounds.rbar_max), result)
