"""Resolving a `synthesis:` scenario: the SDP synthesis, the one step of a scenario that needs cvxpy."""

from __future__ import annotations

from typing import Callable

from .certificate import Certificate
from .synthesis import SynthesisResult, synthesize
from .synthesis_options import SynthesisOptions
from .systems import Problem


def synthesized(problem: Problem, options: SynthesisOptions, progress: Callable[[int, int, str], None] | None = None
                ) -> tuple[Problem, Certificate, float, SynthesisResult]:
    """(problem with the certified ε (max_disturbance: and w̄), certificate, r̄max, the synthesis result)."""
    result = synthesize(problem, options, progress)
    return result.problem, result.certificate, result.verification.bounds.rbar_max, result
