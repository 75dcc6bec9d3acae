"""Hypothesis-generated defective JointState messages on every subscribed topic during a lockstep run:
each is rejected with an ERROR naming the topic, and the run is the same, to the last step, as without them."""

from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaas_ros.bag.reader import records
from gaas_ros.bag.tools import loaded

from paths import CONFIG, ROOT
from rosproc import Process, unique_domain
from inject import run_injected
from reference import assert_equal_trajectories, offline

SIZES = {"/plant/state": 2, "/plant/input": 1, "/abstract/state": 1, "/abstract/input": 1, "/abstract/jumps": 4}
BAD_FLOATS = st.sampled_from([math.nan, math.inf, -math.inf])
FINITE = st.floats(-1e6, 1e6, allow_nan=False)


@st.composite
def defective(draw):
    """(topic, position, sec, nanosec, names, defect): every message has at least one defect."""
    topic = draw(st.sampled_from(sorted(SIZES)))
    size = SIZES[topic]
    defect = draw(st.sampled_from(["length", "non-finite", "off-grid", "duplicate", "future"]))
    if defect == "length":
        n = draw(st.integers(0, 12).filter(lambda k: k != size and (topic != "/abstract/jumps" or k % size)))
        position = draw(st.lists(FINITE, min_size=n, max_size=n))
    elif defect == "non-finite":
        position = draw(st.lists(FINITE, min_size=size, max_size=size))
        position[draw(st.integers(0, size - 1))] = draw(BAD_FLOATS)
    else:
        position = draw(st.lists(FINITE, min_size=size, max_size=size))
    sec, nanosec = {"off-grid": (draw(st.integers(0, 50)), draw(st.integers(1, 99_999_999))),
                    "duplicate": (0, 0),                                 # step 0: long done
                    "future": (draw(st.integers(10_000, 2**31 - 1)), 0)}.get(
        defect, (draw(st.integers(0, 50)), draw(st.integers(0, 9)) * 100_000_000))
    names = draw(st.sampled_from([[], [""] * len(position), [f"n{i}" for i in range(len(position))]]))
    return topic, position, sec, nanosec, names, defect


@settings(max_examples=1, deadline=None, suppress_health_check=list(HealthCheck))
@given(batch=st.lists(defective(), min_size=60, max_size=60))
def test_fuzzed_bad_messages_change_nothing(tmp_path_factory, batch):
    from sensor_msgs.msg import JointState

    path = CONFIG / "case_study_1.yaml"
    bag = tmp_path_factory.mktemp("fuzz") / "fuzz.mcap"
    domain = unique_domain()
    run = Process(["-m", "gaas_ros.cli", "launch", str(path), "--duration", "400", "--record", str(bag),
                   "--foreign-publishers", "accept"], domain,
                  cwd=ROOT)
    messages = []
    for topic, position, sec, nanosec, names, _ in batch:
        msg = JointState()
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.position, msg.name = position, names
        messages.append((topic, msg))
    code = run_injected(run, domain, messages)
    assert code == 0, run.output
    rejected = [st.message for rec in records(bag, ["/diagnostics"]) for st in rec.message().status
                if st.level[0] == 2 and "rejected message" in st.message]
    # one ERROR per injected message (the plant/state and plant/input ones reach two nodes or one)
    readers = {"/plant/state": 2, "/plant/input": 1, "/abstract/state": 1, "/abstract/input": 1, "/abstract/jumps": 1}
    assert len(rejected) == sum(readers[t] for t, *_ in batch), "\n".join(rejected)
    for topic in {t for t, *_ in batch}:
        assert any(topic.lstrip("/") in m for m in rejected), topic
    # nothing injected was used: the run equals the offline one (injected plant/input are in the bag, drop them)
    rec = loaded(str(bag))
    assert_equal_trajectories(rec, offline(path, 0.1, 400.0))
