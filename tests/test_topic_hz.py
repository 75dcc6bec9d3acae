"""`gaas topic hz` keeps a bounded window of arrival times."""

from __future__ import annotations

import pytest

from gaas_ros.ros.graph_tools import RateWindow


def test_the_window_holds_at_most_its_capacity_and_reports_the_newest_arrivals() -> None:
    rates = RateWindow(capacity=1000)
    for k in range(200_000):             # 200 000 arrivals at 1 kHz in one window
        rates.add(k * 1e-3)
        assert len(rates.stamps) <= 1000
    line = rates.report()
    assert line.startswith("average rate: 1000.000\n")
    assert "window: 1000" in line
    assert len(rates.stamps) == 0        # the next window starts empty


def test_each_report_covers_only_its_own_window() -> None:
    rates = RateWindow()
    for k in range(50):
        rates.add(k * 0.01)              # 100 Hz
    assert rates.report().startswith("average rate: 100.000")
    for k in range(11):
        rates.add(10.0 + k * 0.1)        # then 10 Hz: the earlier arrivals do not count
    line = rates.report()
    assert line.startswith("average rate: 10.000") and "window: 11" in line
    assert rates.report() == "no new messages\n"


@pytest.mark.parametrize("capacity", [0, 1])
def test_a_window_needs_room(capacity: int) -> None:
    with pytest.raises(ValueError):
        RateWindow(capacity)
