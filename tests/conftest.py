"""Shared fixtures: the paper's systems and certificate, a loopback-only ROS environment, the loaded-machine
mode (`--cpu-load N`) and the markers of the test tiers (docs/testing.md)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

from gaas_ros.core.certificate import Certificate  # noqa: E402
from gaas_ros.core.systems import LTI, Problem  # noqa: E402

from cpuload import CpuLoad  # noqa: E402

PAPER_M = [[3.9544, 1.1805], [1.1805, 4.2262]]
PAPER_K = [[-1.3298, -1.4108]]
ROS_TESTS = Path(__file__).parent / "ros"


@pytest.hookimpl(tryfirst=True)     # before -m selects, and before pytest-xdist reads the groups
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Everything under tests/ros is `ros`; every `ros` test runs in one pytest-xdist group, so on one
    worker, one after another (under `-n 2 --dist loadgroup` the other worker takes the rest)."""
    for item in items:
        if ROS_TESTS in item.path.parents:
            item.add_marker(pytest.mark.ros)
        if item.get_closest_marker("ros"):
            item.add_marker(pytest.mark.xdist_group("ros"))


def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("gaas_ros")
    group.addoption("--cpu-load", type=int, default=int(os.environ.get("GAAS_CPU_LOAD", "0")), metavar="N",
                    help="run the tests beside N CPU-burning processes (nice 0) that the session starts and "
                         "stops (default: $GAAS_CPU_LOAD or 0)")
    group.addoption("--cpu-load-limit", type=float, default=float(os.environ.get("GAAS_CPU_LOAD_LIMIT", "5400")),
                    metavar="SECONDS", help="hard wall-clock (and CPU) limit of each burner; the session fails if "
                                            "a burner ended before the tests did (default 5400)")


def pytest_report_header(config: pytest.Config) -> str | None:
    n = config.getoption("--cpu-load")
    return f"cpu load: {n} burner(s), each limited to {config.getoption('--cpu-load-limit'):g} s" if n else None


@pytest.fixture(scope="session", autouse=True)
def cpu_load(request: pytest.FixtureRequest):
    """With --cpu-load N: N burners for the whole session, always stopped at its end (by PID)."""
    n = request.config.getoption("--cpu-load")
    if n < 0:
        raise pytest.UsageError(f"--cpu-load: the number of burners must be 0 or more, got {n}")
    if not n:
        yield None
        return
    if os.environ.get("PYTEST_XDIST_WORKER"):
        raise pytest.UsageError("--cpu-load runs in one pytest process: each -n worker would start its own burners")
    load = CpuLoad(n, request.config.getoption("--cpu-load-limit"))
    load.start()
    try:
        yield load
    finally:
        report, failure = load.stop()
        request.config.stash[LOAD_REPORT] = report
        if failure:
            pytest.fail(f"{report}; {failure}")


LOAD_REPORT = pytest.StashKey[str]()


def pytest_terminal_summary(terminalreporter, exitstatus, config: pytest.Config) -> None:  # noqa: ARG001
    if LOAD_REPORT in config.stash:
        terminalreporter.write_line(config.stash[LOAD_REPORT])


@pytest.fixture
def paper_problem() -> Problem:
    concrete = LTI([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], "concrete")
    abstract = LTI([[0]], [[1]], [[1]], "abstract")
    return Problem(concrete, abstract, 0.5, 0.5690, xhat_max=40.1, uhat_max=1.0)


@pytest.fixture
def paper_cert(paper_problem: Problem) -> Certificate:
    return Certificate.build(paper_problem, PAPER_M, PAPER_K, 0.5, [[1], [0]], [[0]], [[0]], [[0], [1]])
