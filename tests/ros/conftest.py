"""Fixtures of the live tests: a ROS domain of their own, and the processes a test starts, stopped and
checked after it as launch_testing's post_shutdown_test checks them (docs/testing.md)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from processes import Processes
from rosproc import unique_domain


@pytest.fixture
def ros_domain() -> int:
    """A ROS_DOMAIN_ID no concurrent test process holds (rosproc.unique_domain)."""
    return unique_domain()


@pytest.fixture
def processes(request: pytest.FixtureRequest, ros_domain: int) -> Iterator[Processes]:
    """The test's process factory (Processes). The exit codes are checked only after a test that passed: a
    failed test's survivors are stopped all the same, and its own failure is the one reported."""
    procs = Processes(ros_domain)
    yield procs
    wrong = procs.stop_all()
    report = request.node.stash.get(CALL_REPORT, None)
    if wrong and report is not None and report.passed:
        pytest.fail("after the test: " + "\n".join(wrong), pytrace=False)


CALL_REPORT = pytest.StashKey[pytest.TestReport]()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    report = yield
    if report.when == "call":
        item.stash[CALL_REPORT] = report
    return report
