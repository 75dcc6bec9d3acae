"""`gaas bag info | play | plot | export` over recordings made by the recorder (or rosbag2)."""

from __future__ import annotations

import csv
import re
import time
from collections import defaultdict
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import yaml

from ..core.errors import InputError
from ..core.scenario import parse_scenario, read_yaml
from ..ros.introspection import flatten, to_plain
from ..ros.messages import state_labels, topic_labels
from .reader import metadata, records, summary

FAILED_JUMP = re.compile(r"jump at τ = ([-+0-9.eE]+)")    # the interface's ERRORs on a jump name its τ


def info_text(path: str) -> str:
    """Like `ros2 bag info`."""
    s = summary(path)
    if s is None or s.statistics is None:
        raise InputError(f"{path}: the MCAP file has no summary (was the recording finalized?)")
    st = s.statistics
    dur = (st.message_end_time - st.message_start_time) / 1e9
    fmt = lambda ns: datetime.fromtimestamp(ns / 1e9, timezone.utc).strftime("%b %d %Y %H:%M:%S.%f UTC")  # noqa: E731
    lines = [f"Files:             {path}",
             f"Bag size:          {Path(path).stat().st_size / 1024:.1f} KiB",
             "Storage id:        mcap",
             f"Duration:          {dur:.6f}s",
             f"Start:             {fmt(st.message_start_time)} ({st.message_start_time / 1e9:.9f})",
             f"End:               {fmt(st.message_end_time)} ({st.message_end_time / 1e9:.9f})",
             f"Messages:          {st.message_count}",
             "Topic information:"]
    for cid, ch in sorted(s.channels.items(), key=lambda kv: kv[1].topic):
        schema = s.schemas.get(ch.schema_id)
        lines.append(f"  Topic: {ch.topic} | Type: {schema.name if schema else '?'} | "
                     f"Count: {st.channel_message_counts.get(cid, 0)} | Serialization Format: {ch.message_encoding}")
    return "\n".join(lines)


def play(path: str, rate: float = 1.0, topics: list[str] | None = None, clock: bool = False,
         delay: float = 1.0, wait_subscribers: int = 0, wait_timeout: float = 30.0) -> int:
    """Republish with the recorded timing (log_time deltas / rate), like `ros2 bag play`."""
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from ..ros.messages import to_time
    from ..ros.message_types import message_class

    if not rate > 0:
        raise InputError(f"--rate: expected a positive number, got {rate}")
    s = summary(path)
    rclpy.init()
    node = rclpy.create_node("gaas_bag_play")
    pubs = {}
    try:
        for ch in s.channels.values():
            if topics and ch.topic not in topics:
                continue
            offered = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "") or "[]") or [{}]
            q = offered[0]
            qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy(q.get("reliability", 1)),
                             durability=DurabilityPolicy(q.get("durability", 2)))
            pubs[ch.topic] = node.create_publisher(message_class(s.schemas[ch.schema_id].name), ch.topic, qos)
        clock_pub = node.create_publisher(Clock, "/clock", 10) if clock else None
        end = time.monotonic() + wait_timeout
        while wait_subscribers and any(p.get_subscription_count() < wait_subscribers for p in pubs.values()):
            if time.monotonic() > end:
                raise InputError(f"--wait-subscribers {wait_subscribers}: not matched within {wait_timeout:g} s")
            time.sleep(0.02)
        time.sleep(delay)                                   # let subscribers discover us
        start_wall, start_log, n = None, None, 0
        for rec in records(path, list(pubs)):
            if start_wall is not None:
                due = start_wall + (rec.log_time - start_log) / 1e9 / rate
                while (wait := due - time.monotonic()) > 0:
                    time.sleep(min(wait, 0.05))
            if clock_pub is not None:
                clock_pub.publish(Clock(clock=to_time(rec.log_time / 1e9)))
            pubs[rec.topic].publish(rec.data)               # the recorded CDR bytes as they are
            n += 1
            if start_wall is None:      # the schedule starts once the first message is out: none goes early
                start_wall, start_log = time.monotonic(), rec.log_time
        time.sleep(0.3)
        print(f"played {n} messages on {len(pubs)} topics")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _short(topic: str) -> str:
    """'/ns/plant/state' → 'plant/state', '/diagnostics' → 'diagnostics'."""
    return "/".join(topic.strip("/").split("/")[-2:]) if topic.count("/") >= 2 else topic.strip("/")


def _series(path: str) -> dict[str, list]:
    """(publish_time, message) by topic without its namespace."""
    data: dict[str, list] = defaultdict(list)
    for rec in records(path):
        data[_short(rec.topic)].append((rec.publish_time, rec.message()))
    return data


def _stamp(m) -> float:
    return round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 9)


def by_stamp(msgs: list, topic: str, size: int, labels: tuple[str, ...] | None = None) -> dict[float, np.ndarray]:
    """The nodes' samples by stamp: the first `size` entries of `position`, from messages labelled as the nodes
    label them (`labels`, default `topic_labels`: x[0] … x[size−1] first; abstract/input has labelled entries
    after them), first per stamp. Anything else on the topic (injected, rejected live) is left out."""
    want, out = list(labels or topic_labels(topic, size)), {}
    for _, m in msgs:
        if list(m.name[:size]) == want and len(m.position) >= size:
            out.setdefault(_stamp(m), np.array(m.position[:size], dtype=float))
    return out


def interface_values(inputs: list, values: list) -> dict[float, float]:
    """The interface's V_g or ‖y − ŷ‖ (std_msgs/Float64, no stamp) by the stamp of its step.

    The interface publishes, per step, plant/input (stamped t_k) and then V_g and ‖y − ŷ‖; a stale realtime step
    publishes plant/input only. So a value belongs to the last plant/input the interface published before it:
    paired by the recording's publish_time (the writer's source time, the same process clock for both).
    Pairing by position would shift every value after a step without one."""
    sent = sorted((p, _stamp(m)) for p, m in inputs)
    times = np.array([p for p, _ in sent], dtype=np.int64)
    out: dict[float, float] = {}
    for p, m in sorted(values, key=lambda pm: pm[0]):
        i = int(np.searchsorted(times, p, side="right")) - 1
        if i >= 0:
            out.setdefault(sent[i][1], float(m.data))
    return out


def loaded(path: str, scenario: str | None = None) -> dict[str, object]:
    """Arrays of a recorded run: t, x, x̂, û, u, V, ‖y − ŷ‖ (nan at a step without one), y, ŷ, jump times,
    failed jump times, and the realized model mismatch per step (None when no disturbance was declared)."""
    meta = metadata(path)
    if scenario:
        text = Path(scenario).read_text()
    elif "scenario" in meta:
        text = meta["scenario"]
    else:
        raise InputError(f"{path}: no embedded scenario; pass --scenario FILE")
    # the plant's model is not needed to read a run (nor is it in the recording): not loaded
    sc = parse_scenario(read_yaml(text, scenario or path), source=scenario or path, models=False)
    d = _series(path)
    for need in ("plant/state", "abstract/state", "abstract/input", "plant/input"):
        if not d.get(need):
            raise InputError(f"{path}: topic {need} has no messages")
    c, a = sc.problem.concrete, sc.problem.abstract
    xs = by_stamp(d["plant/state"], "plant/state", c.n, state_labels(sc))
    xh, uh, us = (by_stamp(d[k], k, size) for k, size in (
        ("abstract/state", a.n), ("abstract/input", a.m), ("plant/input", c.m)))
    t = np.array(sorted(set(xs) & set(xh) & set(uh) & set(us)))
    pick = lambda table: np.array([table[round(tt, 9)] for tt in t])  # noqa: E731
    x, xhat, uhat, u = pick(xs), pick(xh), pick(uh), pick(us)
    mine = [pm for pm in d["plant/input"] if list(pm[1].name) == list(topic_labels("plant/input", c.m))]
    V, err, mismatch = (interface_values(mine, d.get(topic, [])) for topic in (
        "interface/simulation_function", "interface/output_error", "interface/model_mismatch"))
    V, err, mismatch = (np.array([table.get(round(tt, 9), np.nan) for tt in t]) for table in (V, err, mismatch))
    jumps = [float(m.position[i]) for _, m in d.get("abstract/jumps", []) for i, n in enumerate(m.name)
             if n.endswith(".tau")]
    failed = sorted({float(tau) for _, arr in d.get("diagnostics", []) for st in arr.status if st.level[0] >= 2
                     for tau in FAILED_JUMP.findall(st.message)})      # one per jump (a-priori and measured)
    return {"scenario": sc, "meta": meta, "t": t, "x": x, "xhat": xhat, "uhat": uhat, "u": u, "V": V,
            "output_error": err, "y": x @ sc.problem.concrete.C.T, "yhat": xhat @ sc.problem.abstract.C.T,
            "jumps": jumps, "failed_jumps": failed,
            "mismatch": mismatch if d.get("interface/model_mismatch") else None}


def plot(path: str, outdir: str, scenario: str | None = None) -> list[Path]:
    """The paper's Figs. 2–4 from a recording: y and ŷ; ‖y − ŷ‖ with ε and V_g; u with ±b; û; jump markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = loaded(path, scenario)
    sc, t = r["scenario"], r["t"]
    eps, b = sc.problem.epsilon, sc.problem.input_bound
    method = r["meta"].get("method", "gaas")
    mismatch = r["mismatch"]
    fig, ax = plt.subplots(4 if mismatch is None else 5, 1, figsize=(8, 10 if mismatch is None else 12), sharex=True)
    idx = lambda k, i: "" if r[k].shape[1] == 1 else str(i + 1)  # noqa: E731  (components, as plotting.py labels them)
    for i in range(r["y"].shape[1]):
        ax[0].plot(t, r["y"][:, i], label=f"y{idx('y', i)}", lw=1.6)
        ax[0].plot(t, r["yhat"][:, i], "--", label=f"ŷ{idx('y', i)}", lw=1.2)
    ax[0].set_ylabel("output")
    ax[1].plot(t, r["output_error"], label="‖y − ŷ‖")
    ax[1].plot(t, r["V"], ":", label="V_g")
    ax[1].axhline(eps, color="r", ls="--", label=f"ε = {eps:g}")
    ax[1].set_ylabel("‖y − ŷ‖")
    for i in range(r["u"].shape[1]):
        ax[2].step(t, r["u"][:, i], where="post", label=f"u{idx('u', i)}")
    for s in (b, -b):
        ax[2].axhline(s, color="r", ls="--", lw=0.8)
    ax[2].set_ylabel("u (±b dashed)")
    for i in range(r["uhat"].shape[1]):
        ax[3].plot(t, r["uhat"][:, i], label=f"û{idx('uhat', i)}")
    ax[3].set_ylabel("û")
    if mismatch is not None:        # beside its declared bound: above it the guarantee is void (docs/robustness.md)
        w_bar = sc.problem.w_bar
        ax[4].step(t, mismatch, where="pre", label=f"realized mismatch (max {np.nanmax(mismatch):.4g})")
        ax[4].axhline(w_bar, color="r", ls="--", label=f"w̄ = {w_bar:g}")
        ax[4].set_ylabel("mismatch")
        if np.nanmax(mismatch) > 0:   # log: a run far inside w̄ (a MuJoCo plant near its operating point) shows
            ax[4].set_yscale("log")   # its trace orders of magnitude below the bound, not a flat zero
    ax[-1].set_xlabel("t [s]")
    from ..plotting import marked_jumps

    marks = marked_jumps(r["jumps"], [any(abs(tau - f) < 1e-6 for f in r["failed_jumps"]) for tau in r["jumps"]])
    for a in ax:
        for tau, failed in marks:
            a.axvline(tau, color="m" if failed else "0.6", lw=0.7)
        a.grid(alpha=0.3)
        a.legend(loc="best")
    ax[0].set_title(f"{sc.name}: {method} ({r['meta'].get('mode', 'recorded')} run, {Path(path).name})")
    fig.tight_layout()
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    target = out / f"{sc.name}_{method}_recorded.png"
    fig.savefig(target, dpi=120)
    plt.close(fig)
    return [target]


def export_csv(path: str, outdir: str) -> list[Path]:
    """One CSV per topic: log_time, publish_time and every field flattened."""
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    rows: dict[str, list[dict]] = defaultdict(list)
    for rec in records(path):
        rows[rec.topic].append({"log_time": rec.log_time, "publish_time": rec.publish_time,
                                **flatten(to_plain(rec.message()))})
    files = []
    for topic, table in rows.items():
        target = out / (topic.strip("/").replace("/", "__") + ".csv")
        fields = list(dict.fromkeys(k for row in table for k in row))
        with target.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(table)
        files.append(target)
    return files
