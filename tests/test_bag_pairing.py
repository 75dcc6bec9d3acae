"""`gaas bag plot` pairs the interface's V_g and ‖y − ŷ‖ (Float64, no stamp) with the step they belong to by
publish time: after stale realtime steps (plant/input published, no V_g) the values stay on their own steps."""

from __future__ import annotations

from types import SimpleNamespace

from gaas_ros.bag.tools import interface_values


def _input(t: float):
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=int(t), nanosec=round((t % 1) * 1e9))))


def test_values_after_stale_steps_stay_on_their_steps():
    h, stale = 0.1, {3, 4, 7}
    inputs = [(1000 * k, _input(k * h)) for k in range(10)]                      # plant/input of every step
    values = [(1000 * k + 10, SimpleNamespace(data=float(k))) for k in range(10) if k not in stale]
    paired = interface_values(inputs, values[::-1])                             # any order of arrival
    assert paired == {round(k * h, 9): float(k) for k in range(10) if k not in stale}
    # pairing by position would put step 5's value on step 3
    assert paired[round(5 * h, 9)] == 5.0 and round(3 * h, 9) not in paired


def test_a_value_before_any_input_is_not_paired():
    assert interface_values([(1000, _input(0.1))], [(500, SimpleNamespace(data=1.0))]) == {}
