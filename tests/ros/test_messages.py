"""abstract/input as the planner publishes it and as the interface parses it: every defect is a MessageError
that names the topic and the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gaas_ros.core.rollout import IntervalBound
from gaas_ros.ros.compat.cdr import JointStateCodec
from gaas_ros.ros.messages import MessageError, decode, input_labels, input_message, parse_input

TOPIC = "/abstract/input"


def _parsed(position, velocity=None, names=None):
    names = input_labels(2) if names is None else names
    data = JointStateCodec(names).encode(7 * 10**8, np.array(position, dtype=float),
                                         np.zeros(len(position)) if velocity is None else np.array(velocity))
    return parse_input(decode(data, TOPIC, input_labels(2)), 2, TOPIC)


def test_what_the_planner_publishes_parses_back():
    data = input_message(0.7, np.array([0.5, -1.0]), np.array([0.25, 0.0]), IntervalBound(2.0, 3.0, math.inf), 4)
    got = parse_input(decode(data, TOPIC, input_labels(2)), 2, TOPIC)
    assert got.uhat.tolist() == [0.5, -1.0] and got.rate.tolist() == [0.25, 0.0]
    assert got.bound == IntervalBound(2.0, 3.0, math.inf) and got.jumps == 4


@pytest.mark.parametrize("position, velocity, names, says", [
    ([0.0, 0.0, 1, 1, 1, 0], None, ("a", "b", "sup_rate", "sup_xhat", "sup_uhat", "jumps"), "expected the labels"),
    ([math.nan, 0.0, 1, 1, 1, 0], None, None, "non-finite"),
    ([0.0, 0.0, 1, 1, 1, 0], [0, math.inf, 0, 0, 0, 0], None, "non-finite"),
    ([0.0, 0.0, -1, 1, 1, 0], None, None, "must be ≥ 0"),
    ([0.0, 0.0, 1, math.nan, 1, 0], None, None, "must be ≥ 0"),
    ([0.0, 0.0, 1, 1, 1, 0.5], None, None, "whole number"),
    ([0.0, 0.0, 1, 1, 1, math.inf], None, None, "whole number"),
    ([0.0, 0.0, 1, 1, 1, -1], None, None, "whole number"),
    ([0.0, 0.0, 1, 1, 1, 0], [0, 0], None, "must have 6 entries"),
])
def test_each_defect_is_named(position, velocity, names, says):
    with pytest.raises(MessageError, match=f"^{TOPIC}: .*{says}"):
        _parsed(position, velocity, names)
