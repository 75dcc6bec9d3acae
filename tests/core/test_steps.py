"""core/steps.StepGrid: t_k = t0 + k·h computed in one order of operations, stamps mapped back to k to 1 µs."""

from __future__ import annotations

import numpy as np
import pytest

from gaas_ros.core.errors import InputError
from gaas_ros.core.steps import StepGrid


@pytest.mark.parametrize("t0, h", [(0.0, 0.1), (0.3, 0.01), (-2.5, 1e-3), (1e4, 0.7)])
def test_times_are_t0_plus_k_h_bit_for_bit(t0: float, h: float) -> None:
    grid = StepGrid(t0, h, 1000)
    ks = np.arange(1001)
    assert [grid.time_of(int(k)) for k in ks] == [t0 + int(k) * h for k in ks]
    assert np.array_equal(grid.time_of(ks), t0 + ks * h)            # arrays: the same operations
    assert list(grid) == [t0 + k * h for k in range(1001)] and len(grid) == 1001


def test_index_of_maps_a_stamp_back_to_its_step_to_one_microsecond() -> None:
    grid = StepGrid(0.3, 0.01, 500)
    for k in (0, 1, 7, 499, 500, 10_000):                            # past the end: still on the grid
        stamp = round(grid.time_of(k) * 1e9)
        assert grid.index_of_stamp(stamp) == k and grid.index_of(grid.time_of(k)) == k
        assert grid.index_of_stamp(stamp + 999) == k                  # < 1 µs off: t_k
        assert grid.index_of_stamp(stamp + 1001) is None              # > 1 µs off: not on the grid
    assert grid.index_of(0.305) is None


def test_next_index_before_and_inside() -> None:
    grid = StepGrid(1.0, 0.5)
    assert grid.next_index(1.0) == 1 and grid.next_index(1.2) == 1 and grid.next_index(1.5 - 1e-12) == 2
    assert grid.index_before(2.0) == 1 and grid.index_before(2.1) == 2
    assert np.array_equal(grid.inside(1.0, 3.0), [1.5, 2.0, 2.5])   # open interval: neither end
    assert np.array_equal(StepGrid(0.0, 0.1).inside(0.05, 0.35), np.arange(1, 4) * 0.1)


def test_a_grid_without_steps_has_no_end_and_a_bad_step_is_named() -> None:
    with pytest.raises(TypeError, match="without steps"):
        list(StepGrid(0.0, 0.1))
    for h in (0.0, -0.1, float("nan"), float("inf")):
        with pytest.raises(InputError, match="step h: expected a positive number of seconds"):
            StepGrid(0.0, h, 10)
