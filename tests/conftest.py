"""Shared fixtures: the paper's systems and certificate, and a loopback-only ROS environment."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from gaas_ros.core.certificate import Certificate  # noqa: E402
from gaas_ros.core.systems import LTI, Problem  # noqa: E402

PAPER_M = [[3.9544, 1.1805], [1.1805, 4.2262]]
PAPER_K = [[-1.3298, -1.4108]]


@pytest.fixture
def paper_problem() -> Problem:
    concrete = LTI([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], "concrete")
    abstract = LTI([[0]], [[1]], [[1]], "abstract")
    return Problem(concrete, abstract, 0.5, 0.5690, xhat_max=40.1, uhat_max=1.0)


@pytest.fixture
def paper_cert(paper_problem: Problem) -> Certificate:
    return Certificate.build(paper_problem, PAPER_M, PAPER_K, 0.5, [[1], [0]], [[0]], [[0]], [[0], [1]])

